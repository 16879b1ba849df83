#include "vantage/motion/map_checker.hpp"

#include <algorithm>
#include <cmath>
#include <deque>

namespace vantage::motion {

namespace {
constexpr int kBrick = map::OccupancyMap::kBrick;
}

MapChecker::MapChecker(const map::OccupancyMap& map, const kinematics::RobotCollisionModel& robot,
                       MapCheckerSettings settings)
    : map_(map), robot_(robot) {
  const auto& spec = map_.spec();
  step_m_ = settings.step_m > 0.0 ? settings.step_m : spec.voxel_m;
  brick_dims_ = (spec.dims.array() + kBrick - 1) / kBrick;
  brick_count_ = static_cast<std::size_t>(brick_dims_.x()) * static_cast<std::size_t>(brick_dims_.y()) *
                 static_cast<std::size_t>(brick_dims_.z());
  mark_.assign(brick_count_, 0);
}

BrickId MapChecker::brick_of(const Eigen::Vector3i& key) const {
  const Eigen::Vector3i b = key / kBrick;
  return static_cast<BrickId>(b.x() + brick_dims_.x() * (b.y() + brick_dims_.y() * b.z()));
}

void MapChecker::add_overlapped(const map::Sphere& s, std::vector<BrickId>& out) const {
  const auto& spec = map_.spec();
  const Eigen::Vector3d r = Eigen::Vector3d::Constant(s.radius_m);
  Eigen::Vector3i lo = spec.key_at(s.center_m - r), hi = spec.key_at(s.center_m + r);
  lo = lo.cwiseMax(0);
  hi = hi.cwiseMin(spec.dims - Eigen::Vector3i::Ones());
  lo /= kBrick;
  hi /= kBrick;
  for (int z = lo.z(); z <= hi.z(); ++z)
    for (int y = lo.y(); y <= hi.y(); ++y)
      for (int x = lo.x(); x <= hi.x(); ++x) {
        const auto b = static_cast<BrickId>(x + brick_dims_.x() * (y + brick_dims_.y() * z));
        if (mark_[b] != stamp_) {
          mark_[b] = stamp_;
          out.push_back(b);
        }
      }
}

CheckResult MapChecker::check_spheres(const Joints& q, std::vector<BrickId>* touched) const {
  ++configs_checked_;
  robot_.spheres(q, robot_spheres_);
  spheres_.resize(robot_spheres_.size());
  for (std::size_t i = 0; i < robot_spheres_.size(); ++i)
    spheres_[i] = map::Sphere{robot_spheres_[i].center_m, robot_spheres_[i].radius_m};

  map::QueryOptions fast;
  fast.stop_at_unknown = true;  // unknown blocks motion as much as occupied does
  CheckResult r;
  const map::VolumeStatus all = map_.spheres(spheres_, fast);
  if (all == map::VolumeStatus::kFree) {
    r.status = Status::kFree;
    if (touched)
      for (const auto& s : spheres_) add_overlapped(s, *touched);
    return r;
  }
  if (all == map::VolumeStatus::kOccupied) {
    r.status = Status::kOccupied;
    return r;
  }
  // Unknown: find the first sphere and voxel responsible, to watch only its brick.
  r.status = Status::kUnknown;
  const auto& spec = map_.spec();
  for (const auto& s : spheres_) {
    const map::VolumeStatus st = map_.sphere(s, fast);
    if (st == map::VolumeStatus::kFree) continue;
    if (st == map::VolumeStatus::kOccupied) {
      r.status = Status::kOccupied;
      return r;
    }
    const Eigen::Vector3d rv = Eigen::Vector3d::Constant(s.radius_m);
    const Eigen::Vector3i lo = spec.key_at(s.center_m - rv), hi = spec.key_at(s.center_m + rv);
    if (!spec.contains(lo) || !spec.contains(hi)) {
      // Leaves the workspace: unknown for good, nothing to watch.
      r.blocker_point_m = s.center_m.cast<float>();
      return r;
    }
    const double r2 = s.radius_m * s.radius_m;
    const double h = 0.5 * spec.voxel_m;
    for (int z = lo.z(); z <= hi.z(); ++z)
      for (int y = lo.y(); y <= hi.y(); ++y)
        for (int x = lo.x(); x <= hi.x(); ++x) {
          const Eigen::Vector3i key(x, y, z);
          if (map_.at_key(key) != map::Occupancy::kUnknown) continue;
          const Eigen::Vector3d c = spec.center(key);
          const Eigen::Vector3d d = ((s.center_m - c).cwiseAbs().array() - h).cwiseMax(0.0).matrix();
          if (d.squaredNorm() > r2 + 1e-12) continue;
          r.blocker_point_m = c.cast<float>();
          if (touched) touched->push_back(brick_of(key));
          return r;
        }
    // The map counted an unknown voxel this test did not find (a more conservative touch test):
    // watch every brick the sphere overlaps.
    r.blocker_point_m = s.center_m.cast<float>();
    ++stamp_;
    if (touched) add_overlapped(s, *touched);
    return r;
  }
  return r;
}

CheckResult MapChecker::check_config(const Joints& q, std::vector<BrickId>* touched) const {
  ++stamp_;
  return check_spheres(q, touched);
}

int MapChecker::motion_samples(const Joints& a, const Joints& b) const {
  const double d = robot_.max_displacement_m(a, b);
  return std::max(2, static_cast<int>(std::ceil(d / step_m_)) + 1);
}

CheckResult MapChecker::check_motion(const Joints& a, const Joints& b, std::vector<BrickId>* touched) const {
  ++stamp_;
  const int n = motion_samples(a, b) - 1;  // intervals
  // Ends first, then bisection: obstacles and unknown space are found early on average.
  auto at = [&](int i) -> Joints { return a + (b - a) * (static_cast<double>(i) / n); };
  // On a non-free sample only the blocker's bricks stay in `touched`.
  auto check = [&](const Joints& q) {
    const std::size_t before = touched ? touched->size() : 0;
    CheckResult res = check_spheres(q, touched);
    if (res.status != Status::kFree && touched)
      touched->erase(touched->begin(), touched->begin() + static_cast<std::ptrdiff_t>(before));
    return res;
  };
  CheckResult r = check(a);
  if (r.status != Status::kFree) return r;
  r = check(b);
  if (r.status != Status::kFree) return r;
  std::deque<std::pair<int, int>> intervals;
  if (n > 1) intervals.emplace_back(0, n);
  while (!intervals.empty()) {
    const auto [lo, hi] = intervals.front();
    intervals.pop_front();
    const int mid = (lo + hi) / 2;
    r = check(at(mid));
    if (r.status != Status::kFree) return r;
    if (mid - lo > 1) intervals.emplace_back(lo, mid);
    if (hi - mid > 1) intervals.emplace_back(mid, hi);
  }
  return r;
}

bool MapChecker::self_collision(const Joints& q) const { return robot_.self_collision(q); }

bool MapChecker::motion_self_collision(const Joints& a, const Joints& b) const {
  const int n = motion_samples(a, b) - 1;
  if (robot_.self_collision(a) || robot_.self_collision(b)) return true;
  for (int i = 1; i < n; ++i)
    if (robot_.self_collision(a + (b - a) * (static_cast<double>(i) / n))) return true;
  return false;
}

BrickChange MapChecker::summarize(const map::MapDelta& delta) const {
  BrickChange out;
  const auto& spec = map_.spec();
  ++stamp_;
  const std::uint32_t changed_stamp = stamp_;
  ++stamp_;
  const std::uint32_t lost_stamp = stamp_;
  const std::size_t voxels = spec.voxel_count();
  for (const auto& [index, state] : delta.changes) {
    if (index >= voxels) continue;
    const map::Occupancy old = map_.at_index(index);
    if (old == state) continue;
    const BrickId b = brick_of(spec.key(index));
    if (old == map::Occupancy::kFree) {
      if (mark_[b] != lost_stamp) {
        if (mark_[b] != changed_stamp) out.changed.push_back(b);
        mark_[b] = lost_stamp;
        out.lost_free.push_back(b);
      }
    } else if (mark_[b] != changed_stamp && mark_[b] != lost_stamp) {
      mark_[b] = changed_stamp;
      out.changed.push_back(b);
    }
  }
  return out;
}

}  // namespace vantage::motion
