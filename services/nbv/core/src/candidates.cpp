#include "vantage/nbv/candidates.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <unordered_set>

#include "vantage/core/parallel.hpp"

namespace vantage::nbv {

OverlapEvaluator::OverlapEvaluator(std::span<const Eigen::Vector3f> model_points,
                                   std::span<const Eigen::Vector3d> targets, const sensor_model::SensorSpec& spec,
                                   const OverlapSettings& settings)
    : spec_(spec), settings_(settings) {
  settings_.image_bins = std::clamp(settings_.image_bins, 4, 512);
  const double vox = settings_.voxel_m > 0 ? settings_.voxel_m : 0.005;
  std::unordered_set<std::uint64_t> seen;
  for (const auto& p : model_points) {
    if (!p.allFinite()) continue;
    const Eigen::Vector3i k = (p.cast<double>() / vox).array().floor().cast<int>();
    const std::uint64_t key = (static_cast<std::uint64_t>(k.x() + (1 << 20)) << 42) ^
                              (static_cast<std::uint64_t>(k.y() + (1 << 20)) << 21) ^ static_cast<std::uint64_t>(k.z() + (1 << 20));
    if (seen.insert(key).second) points_.push_back(p);
  }
  model_count_ = points_.size();
  for (const auto& t : targets)
    if (t.allFinite()) points_.push_back(t.cast<float>());
  const int B = settings_.image_bins;
  for (int v = 0; v < B; ++v)
    for (int u = 0; u < B; ++u) {
      const double ax = ((u + 0.5) / B - 0.5) * spec_.fov_rad, ay = ((v + 0.5) / B - 0.5) * spec_.fov_rad;
      cone_bins_ += std::hypot(ax, ay) <= spec_.fov_rad / 2;
    }
}

double OverlapEvaluator::fraction(const geometry::Pose& T_world_sensor) const {
  if (model_count_ == 0 || cone_bins_ == 0) return 0.0;
  const int B = settings_.image_bins;
  std::vector<float> depth(static_cast<std::size_t>(B * B), std::numeric_limits<float>::infinity());
  std::vector<std::uint8_t> model(static_cast<std::size_t>(B * B), 0);
  const Eigen::Matrix3f Rt = T_world_sensor.linear().transpose().cast<float>();
  const Eigen::Vector3f o = T_world_sensor.translation().cast<float>();
  const float half = static_cast<float>(spec_.fov_rad / 2), fov = static_cast<float>(spec_.fov_rad);
  const float rmin = static_cast<float>(spec_.min_range_m), rmax = static_cast<float>(spec_.max_range_m);
  for (std::size_t i = 0; i < points_.size(); ++i) {
    const Eigen::Vector3f v = Rt * (points_[i] - o);
    if (v.z() <= 0.0f) continue;
    const float r = v.norm();
    if (r < rmin || r > rmax) continue;
    const float lateral = std::hypot(v.x(), v.y());
    const float t = std::atan2(lateral, v.z());
    if (t > half) continue;
    const float ax = lateral > 0 ? t * v.x() / lateral : 0.0f, ay = lateral > 0 ? t * v.y() / lateral : 0.0f;
    const int u = std::clamp(static_cast<int>((ax / fov + 0.5f) * static_cast<float>(B)), 0, B - 1);
    const int w = std::clamp(static_cast<int>((ay / fov + 0.5f) * static_cast<float>(B)), 0, B - 1);
    const std::size_t b = static_cast<std::size_t>(w * B + u);
    if (r < depth[b]) {
      depth[b] = r;
      model[b] = i < model_count_ ? 1 : 0;
    }
  }
  int covered = 0;
  for (auto m : model) covered += m;
  return std::min(1.0, static_cast<double>(covered) / cone_bins_);
}

ViewCandidate make_candidate(const ViewpointSpace& space, std::uint32_t v) {
  ViewCandidate c;
  c.viewpoint = v;
  c.cell = space.cell(v);
  c.position_m = space.position(v / space.orientation_count());
  c.axis = space.axis(v % space.orientation_count());
  c.T_world_sensor = space.pose(v);
  c.roll_free = true;
  return c;
}

namespace {

struct PoolEntry {
  double score;     // count, or count per unit of motion
  std::uint32_t count;
  float alignment;  // cosine between the axis and the direction to the ROI centre (tie-break)
  std::uint32_t viewpoint;
};

bool better(const PoolEntry& a, const PoolEntry& b) {
  if (a.score != b.score) return a.score > b.score;
  if (a.count != b.count) return a.count > b.count;
  if (a.alignment != b.alignment) return a.alignment > b.alignment;
  return a.viewpoint < b.viewpoint;
}

/// Each enabled position's best `max_per_position` orientations, all of them best first.
std::vector<PoolEntry> candidate_pool(const ViewpointSpace& space, std::span<const std::uint32_t> counts,
                                      std::span<const std::uint8_t> positions, const SelectionSettings& settings,
                                      const std::optional<Eigen::Vector3d>& from, SelectionStats& st) {
  const std::uint32_t no = space.orientation_count();
  const int per_pos = std::max(1, settings.max_per_position);
  std::vector<PoolEntry> pool;
  std::vector<PoolEntry> best;
  for (std::uint32_t pos = 0; pos < space.position_count(); ++pos) {
    if (positions.empty() ? !space.position_enabled(pos) : positions[pos] == 0) continue;
    const std::uint32_t* c = counts.data() + std::size_t{pos} * no;
    const std::uint32_t m = *std::max_element(c, c + no);
    if (m == 0) continue;
    ++st.nonzero_positions;
    const Eigen::Vector3d to_c = (space.center() - space.position(pos)).normalized();
    const double scale = settings.motion_scale_m;
    const double per_motion = from && scale > 0.0 ? scale / (scale + (space.position(pos) - *from).norm()) : 1.0;
    best.clear();
    // the top per_pos orientations: those at the top counts (few distinct values), ranked fully
    std::uint32_t floor_count = m;
    for (;;) {
      std::size_t n = 0;
      for (std::uint32_t o = 0; o < no; ++o) n += c[o] >= floor_count;
      if (static_cast<int>(n) >= per_pos || floor_count == 1) break;
      --floor_count;
    }
    for (std::uint32_t o = 0; o < no; ++o)
      if (c[o] >= floor_count)
        best.push_back({c[o] * per_motion, c[o], static_cast<float>(space.axis(o).dot(to_c)), pos * no + o});
    const std::size_t keep = std::min<std::size_t>(best.size(), static_cast<std::size_t>(per_pos));
    std::partial_sort(best.begin(), best.begin() + static_cast<std::ptrdiff_t>(keep), best.end(), better);
    pool.insert(pool.end(), best.begin(), best.begin() + static_cast<std::ptrdiff_t>(keep));
  }
  std::sort(pool.begin(), pool.end(), better);
  return pool;
}

}  // namespace

std::vector<ViewCandidate> select_top(const ViewpointSpace& space, std::span<const std::uint32_t> counts,
                                      const OverlapEvaluator* overlap, const OverlapSettings& overlap_settings,
                                      const SelectionSettings& settings, SelectionStats* stats,
                                      std::span<const std::uint8_t> positions,
                                      const std::optional<Eigen::Vector3d>& from) {
  const auto t0 = std::chrono::steady_clock::now();
  SelectionStats local;
  SelectionStats& st = stats ? *stats : local;
  std::vector<ViewCandidate> out;
  if (counts.size() != space.size() || settings.top_k <= 0) return out;
  if (!positions.empty() && positions.size() != space.position_count()) return out;
  const std::vector<PoolEntry> pool = candidate_pool(space, counts, positions, settings, from, st);
  const std::size_t examine = std::min<std::size_t>(pool.size(), static_cast<std::size_t>(std::max(settings.pool, settings.top_k)));
  // The overlap of the next candidates in chunks on all cores (1 ms each late in a chair run, the
  // model's points projected into the sensor's image); accepted in order, as one by one would.
  const int threads = thread_count(settings.threads);
  std::vector<ViewCandidate> chunk;
  for (std::size_t i = 0; i < examine && static_cast<int>(out.size()) < settings.top_k;) {
    const std::size_t need = static_cast<std::size_t>(settings.top_k) - out.size();
    const std::size_t n = std::min(examine - i, std::max<std::size_t>(need + need / 2, 16));
    chunk.clear();
    for (std::size_t k = 0; k < n; ++k) {
      ViewCandidate c = make_candidate(space, pool[i + k].viewpoint);
      c.count = pool[i + k].count;
      c.score = pool[i + k].score;
      chunk.push_back(c);
    }
    if (overlap) {
      parallel_for(threads, n, [&](int, std::size_t k) {
        chunk[k].overlap_fraction = overlap->fraction(chunk[k].T_world_sensor);
        chunk[k].overlap_ok = chunk[k].overlap_fraction >= overlap_settings.min_fraction;
      });
    }
    for (std::size_t k = 0; k < n && static_cast<int>(out.size()) < settings.top_k; ++k) {
      ViewCandidate& c = chunk[k];
      if (overlap) {
        ++st.examined;
        if (!c.overlap_ok && settings.require_overlap) {
          ++st.rejected_overlap;
          continue;
        }
      } else {
        c.overlap_ok = !settings.require_overlap;
      }
      out.push_back(c);
    }
    i += n;
  }
  st.ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

}  // namespace vantage::nbv
