#include "vantage/motion/map_checker.hpp"

#include <algorithm>
#include <bit>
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
  refresh_all();
}

void MapChecker::refresh_brick(BrickId b) {
  const auto& spec = map_.spec();
  const int bx = static_cast<int>(b % static_cast<BrickId>(brick_dims_.x()));
  const int by = static_cast<int>((b / static_cast<BrickId>(brick_dims_.x())) % static_cast<BrickId>(brick_dims_.y()));
  const int bz = static_cast<int>(b / static_cast<BrickId>(brick_dims_.x() * brick_dims_.y()));
  BrickMask m{};
  const auto states = map_.states();
  for (int z = 0; z < kBrick; ++z)
    for (int y = 0; y < kBrick; ++y)
      for (int x = 0; x < kBrick; ++x) {
        const Eigen::Vector3i key(bx * kBrick + x, by * kBrick + y, bz * kBrick + z);
        const std::uint64_t bit = std::uint64_t{1} << (x + kBrick * y);
        if (!spec.contains(key)) {
          m.nonfree[z] |= bit;
          continue;
        }
        const auto st = static_cast<map::Occupancy>(states[spec.index(key)]);
        if (st != map::Occupancy::kFree) m.nonfree[z] |= bit;
        if (st == map::Occupancy::kOccupied) m.occupied[z] |= bit;
      }
  masks_[b] = m;
  std::uint64_t any = 0;
  for (int z = 0; z < kBrick; ++z) any |= m.nonfree[z];
  any_nonfree_[b] = any != 0;
}

void MapChecker::refresh_all() {
  masks_.assign(brick_count_, BrickMask{});
  any_nonfree_.assign(brick_count_, 1);
  for (BrickId b = 0; b < brick_count_; ++b) refresh_brick(b);
}

void MapChecker::refresh(const BrickChange& change) {
  for (BrickId b : change.changed)
    if (b < brick_count_) refresh_brick(b);
}

Status MapChecker::sphere_status(const map::Sphere& s, BrickId& blocker, Eigen::Vector3f& point) const {
  const auto& spec = map_.spec();
  const double v = spec.voxel_m;
  const double r = s.radius_m;
  const Eigen::Vector3d c = s.center_m;
  const Eigen::Vector3d rv = Eigen::Vector3d::Constant(r);
  const Eigen::Vector3i lo = spec.key_at(c - rv), hi = spec.key_at(c + rv);
  blocker = kNoBrick;
  if (!spec.contains(lo) || !spec.contains(hi)) {
    point = c.cast<float>();
    return Status::kUnknown;  // leaves the workspace: unknown for good
  }
  const Eigen::Vector3i blo = lo / kBrick, bhi = hi / kBrick;
  // Distance from c along one axis to the slab of voxel k (0 inside).
  auto slab = [&](int axis, int k) {
    const double a = spec.origin_m[axis] + k * v, b = a + v;
    return c[axis] < a ? a - c[axis] : (c[axis] > b ? c[axis] - b : 0.0);
  };
  const double r2 = r * r;
  for (int bz = blo.z(); bz <= bhi.z(); ++bz)
    for (int by = blo.y(); by <= bhi.y(); ++by)
      for (int bx = blo.x(); bx <= bhi.x(); ++bx) {
        const auto b = static_cast<BrickId>(bx + brick_dims_.x() * (by + brick_dims_.y() * bz));
        if (!any_nonfree_[b]) continue;
        const BrickMask& m = masks_[b];
        const int z0 = std::max(lo.z(), bz * kBrick), z1 = std::min(hi.z(), bz * kBrick + kBrick - 1);
        const int y0 = std::max(lo.y(), by * kBrick), y1 = std::min(hi.y(), by * kBrick + kBrick - 1);
        for (int z = z0; z <= z1; ++z) {
          const std::uint64_t nz = m.nonfree[z - bz * kBrick];
          if (!nz) continue;
          const double dz = slab(2, z);
          const double rz = r2 - dz * dz;
          if (rz < 0.0) continue;
          for (int y = y0; y <= y1; ++y) {
            const int yl = y - by * kBrick;
            const std::uint64_t row = (nz >> (kBrick * yl)) & 0xffu;
            if (!row) continue;
            const double dy = slab(1, y);
            const double ry = rz - dy * dy;
            if (ry < 0.0) continue;
            const double w = std::sqrt(ry);
            // Voxels whose x slab lies within w of c.x.
            const int xa = std::max(bx * kBrick, static_cast<int>(std::floor((c.x() - w - spec.origin_m.x()) / v)));
            const int xb = std::min(bx * kBrick + kBrick - 1, static_cast<int>(std::floor((c.x() + w - spec.origin_m.x()) / v)));
            if (xa > xb) continue;
            const std::uint64_t range = ((std::uint64_t{1} << (xb - xa + 1)) - 1) << (xa - bx * kBrick);
            const std::uint64_t hit = row & range;
            if (!hit) continue;
            const std::uint64_t occ = (m.occupied[z - bz * kBrick] >> (kBrick * yl)) & range;
            if (occ) return Status::kOccupied;
            const int xl = std::countr_zero(hit);
            blocker = b;
            point = spec.center(Eigen::Vector3i(bx * kBrick + xl, y, z)).cast<float>();
            return Status::kUnknown;
          }
        }
      }
  return Status::kFree;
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

  CheckResult r;
  r.status = Status::kFree;
  for (const auto& s : spheres_) {
    BrickId blocker = kNoBrick;
    Eigen::Vector3f point;
    const Status st = sphere_status(s, blocker, point);
    if (st == Status::kFree) continue;
    r.status = st;
    r.blocker_point_m = point;
    if (st == Status::kUnknown && touched && blocker != kNoBrick) touched->push_back(blocker);
    return r;
  }
  if (touched)
    for (const auto& s : spheres_) add_overlapped(s, *touched);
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

namespace {
// Sphere-cube distance test, as the map query counts a touch; `lo`/`hi` bound the voxel centres.
bool spheres_touch(const std::vector<kinematics::Sphere>& spheres, std::span<const Eigen::Vector3f> voxels,
                   const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, double h) {
  for (const auto& s : spheres) {
    const double r2 = s.radius_m * s.radius_m;
    const Eigen::Vector3d gap =
        ((lo.array() - h - s.center_m.array()).cwiseMax(s.center_m.array() - hi.array() - h)).cwiseMax(0.0).matrix();
    if (gap.squaredNorm() > r2) continue;  // misses every voxel of the set
    for (const auto& v : voxels) {
      const Eigen::Vector3d d = ((s.center_m - v.cast<double>()).cwiseAbs().array() - h).cwiseMax(0.0).matrix();
      if (d.squaredNorm() <= r2 + 1e-12) return true;
    }
  }
  return false;
}
}  // namespace

bool MapChecker::config_touches(const Joints& q, std::span<const Eigen::Vector3f> voxels) const {
  if (voxels.empty()) return false;
  Eigen::Vector3d lo = voxels.front().cast<double>(), hi = lo;
  for (const auto& v : voxels) {
    lo = lo.cwiseMin(v.cast<double>());
    hi = hi.cwiseMax(v.cast<double>());
  }
  robot_.spheres(q, robot_spheres_);
  return spheres_touch(robot_spheres_, voxels, lo, hi, 0.5 * map_.spec().voxel_m);
}

bool MapChecker::motion_touches(const Joints& a, const Joints& b, std::span<const Eigen::Vector3f> voxels) const {
  if (voxels.empty()) return false;
  Eigen::Vector3d lo = voxels.front().cast<double>(), hi = lo;
  for (const auto& v : voxels) {
    lo = lo.cwiseMin(v.cast<double>());
    hi = hi.cwiseMax(v.cast<double>());
  }
  const double h = 0.5 * map_.spec().voxel_m;
  const int n = motion_samples(a, b) - 1;
  for (int i = 0; i <= n; ++i) {
    robot_.spheres(a + (b - a) * (static_cast<double>(i) / n), robot_spheres_);
    if (spheres_touch(robot_spheres_, voxels, lo, hi, h)) return true;
  }
  return false;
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
      out.lost_voxels.emplace_back(b, spec.center(spec.key(index)).cast<float>());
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
  std::stable_sort(out.lost_voxels.begin(), out.lost_voxels.end(),
                   [](const auto& x, const auto& y) { return x.first < y.first; });
  return out;
}

}  // namespace vantage::motion
