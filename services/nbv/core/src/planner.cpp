#include "vantage/nbv/planner.hpp"

#include <algorithm>
#include <chrono>
#include <random>
#include <string>
#include <tuple>

#include "vantage/core/parallel.hpp"
#include "vantage/map/occupancy_map.hpp"

namespace vantage::nbv {
namespace {
using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }
}  // namespace

NbvPlanner::NbvPlanner(const Eigen::Vector3d& roi_center_m, const sensor_model::SensorSpec& sensor,
                       const PlannerSettings& settings)
    : settings_(settings), sensor_(sensor) {
  if (auto ok = sensor_.validate(); !ok) throw ConfigError("nbv: sensor: " + ok.error().message);
  settings_.search.fov_rad = sensor_.fov_rad;
  settings_.search.min_range_m = sensor_.min_range_m;
  settings_.search.max_range_m = sensor_.max_range_m;
  settings_.search.breakdown_angle_rad = sensor_.breakdown_angle_rad;
  space_ = std::make_unique<ViewpointSpace>(roi_center_m, settings_.space);
  search_ = std::make_unique<NbvSearch>(*space_, settings_.search);
  rays_ = std::make_unique<sensor_model::RayTable>(sensor_);
}

NbvPlanner::~NbvPlanner() = default;

const OcclusionGrid* NbvPlanner::grid_for(const map::OccupancyMap* map, double& ms) {
  ms = 0.0;
  if (map == nullptr) return nullptr;
  if (!grid_valid_ || grid_map_ != map || grid_version_ != map->version()) {
    const auto t0 = Clock::now();
    grid_ = OcclusionGrid::from_map(*map, settings_.search.occlusion.unknown_blocks);
    grid_version_ = map->version();
    grid_map_ = map;
    grid_valid_ = true;
    ms = ms_since(t0);
  }
  return &grid_;
}

std::vector<std::uint32_t> NbvPlanner::views_at_center(std::uint32_t position) const {
  // orientations whose gaze cone contains the ROI centre
  std::vector<std::uint32_t> out;
  const Eigen::Vector3d to_c = (space_->center() - space_->position(position)).normalized();
  const double c = std::cos(sensor_.fov_rad / 2);
  for (std::uint32_t o = 0; o < space_->orientation_count(); ++o)
    if (space_->axis(o).dot(to_c) >= c) out.push_back(position * space_->orientation_count() + o);
  return out;
}

void NbvPlanner::count_targets(const PlanInput& input, std::vector<ViewCandidate>& candidates, PlanResult& result) {
  std::vector<SearchTarget> st;
  if (!input.given_targets.empty()) {
    st.assign(input.given_targets.begin(), input.given_targets.end());
  } else {
    const PointIndex model({input.model_points.begin(), input.model_points.end()});
    result.normals = estimate_normals(input.targets, model, settings_.normals);
    for (const Target& t : input.targets) st.push_back({t.position_m, t.normal});
  }
  result.targets_used = st.size();
  if (st.empty() || candidates.empty()) return;
  const OcclusionGrid* grid = grid_for(input.map, result.grid_ms);
  std::vector<std::uint32_t> views;
  for (const auto& c : candidates) views.push_back(c.viewpoint);
  const auto counts = search_->brute_force(st, views, [grid](const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
    return grid != nullptr && grid->blocked(b, a);  // the same walk as the search, from the target's side
  });
  for (std::size_t i = 0; i < candidates.size(); ++i) candidates[i].count = counts[i];
}

Expected<PlanResult> NbvPlanner::plan(const PlanInput& input, Method method) {
  const auto t0 = Clock::now();
  for (std::size_t i = 0; i < input.targets.size(); ++i)
    if (!input.targets[i].position_m.allFinite())
      return fail(ErrorCode::kInvalidArgument, "nbv: target " + std::to_string(i) + " has a non-finite position");
  if (auto ok = NbvSearch::sanitize(input.given_targets); !ok) return std::unexpected(ok.error());
  for (std::size_t i = 0; i < input.model_points.size(); ++i)
    if (!input.model_points[i].allFinite())
      return fail(ErrorCode::kInvalidArgument, "nbv: model point " + std::to_string(i) + " is not finite");
  PlanResult result;
  result.method = method;
  Expected<PlanResult> r = fail(ErrorCode::kFailed, "nbv: no method");
  switch (method) {
    case Method::kPaper: r = plan_targets(input, std::move(result)); break;
    case Method::kRandom: r = plan_random(input, std::move(result)); break;
    case Method::kVolumetric: r = plan_information_gain(input, std::move(result)); break;
  }
  if (r) r->total_ms = ms_since(t0);
  return r;
}

namespace {

// FNV-1a over the bytes of the search's inputs: equal keys mean the same targets, model and map.
struct Fnv {
  std::uint64_t h = 1469598103934665603ull;
  void bytes(const void* p, std::size_t n) {
    const auto* b = static_cast<const unsigned char*>(p);
    for (std::size_t i = 0; i < n; ++i) h = (h ^ b[i]) * 1099511628211ull;
  }
  template <class T>
  void value(const T& v) { bytes(&v, sizeof v); }
};

}  // namespace

Expected<PlanResult> NbvPlanner::plan_targets(const PlanInput& input, PlanResult result) {
  Fnv key;
  for (const Target& t : input.targets) {
    key.value(t.kind);
    for (const auto* v : {&t.position_m, &t.surface_m, &t.other_end_m, &t.sensor_origin_m}) key.bytes(v->data(), 3 * sizeof(double));
  }
  for (const SearchTarget& t : input.given_targets) {
    key.bytes(t.position_m.data(), 3 * sizeof(double));
    key.bytes(t.normal.data(), 3 * sizeof(double));
  }
  key.bytes(input.model_points.data(), input.model_points.size() * sizeof(Eigen::Vector3f));
  key.value(input.map);
  key.value(input.map != nullptr ? input.map->version() : 0);
  key.value(input.targets.size());
  key.value(input.given_targets.size());
  SearchCache& cache = search_cache_;
  if (cache.valid && cache.key == key.h && cache.normals.size() == input.targets.size()) {
    for (std::size_t i = 0; i < input.targets.size(); ++i)
      std::tie(input.targets[i].normal, input.targets[i].normal_from_pca) = cache.normals[i];
    result.normals = cache.normal_stats;
    result.search = cache.stats;
  } else {
    cache.valid = false;
    std::vector<SearchTarget>& st = cache.targets;
    st.clear();
    if (!input.given_targets.empty()) {
      st.assign(input.given_targets.begin(), input.given_targets.end());
    } else {
      const auto tn = Clock::now();
      const PointIndex model({input.model_points.begin(), input.model_points.end()});
      result.normals = estimate_normals(input.targets, model, settings_.normals);
      result.normals_ms = ms_since(tn);
      st.reserve(input.targets.size());
      for (const Target& t : input.targets) st.push_back({t.position_m, t.normal});
    }
    const OcclusionGrid* grid = grid_for(input.map, result.grid_ms);
    auto stats = search_->run(st, grid, counts_);
    if (!stats) return std::unexpected(stats.error());
    result.search = *stats;
    cache.normals.clear();
    for (const Target& t : input.targets) cache.normals.emplace_back(t.normal, t.normal_from_pca);
    cache.normal_stats = result.normals;
    cache.stats = *stats;
    cache.key = key.h;
    cache.valid = true;
  }
  std::vector<Eigen::Vector3d> target_points;
  for (const SearchTarget& t : cache.targets) target_points.push_back(t.position_m);
  result.targets_used = cache.targets.size();
  const OverlapEvaluator overlap(input.model_points, target_points, sensor_, settings_.overlap);
  const std::vector<std::uint8_t> positions = candidate_positions(input, result.selection);
  result.candidates = select_top(*space_, counts_, input.model_points.empty() ? nullptr : &overlap, settings_.overlap,
                                 settings_.selection, &result.selection, positions, input.sensor_position_m);
  return result;
}

std::vector<std::uint8_t> NbvPlanner::candidate_positions(const PlanInput& input, SelectionStats& stats) const {
  std::vector<std::uint8_t> keep(space_->position_count(), 0);
  const double clearance = settings_.selection.sensor_clearance_m;
  std::size_t blocked = 0;
  for (std::uint32_t p = 0; p < space_->position_count(); ++p) {
    if (!space_->position_enabled(p) || (input.near && !input.near->keeps(space_->position(p)))) continue;
    if (input.map && input.map->sphere({space_->position(p), clearance}) == map::VolumeStatus::kOccupied) {
      ++blocked;
      continue;
    }
    keep[p] = 1;
  }
  stats.blocked_positions = blocked;
  return keep;
}

std::vector<std::uint32_t> NbvPlanner::enabled_positions(const PlanInput& input, SelectionStats& stats) const {
  const std::vector<std::uint8_t> keep = candidate_positions(input, stats);
  std::vector<std::uint32_t> enabled;
  for (std::uint32_t p = 0; p < keep.size(); ++p)
    if (keep[p]) enabled.push_back(p);
  return enabled;
}

Expected<PlanResult> NbvPlanner::plan_random(const PlanInput& input, PlanResult result) {
  std::mt19937_64 rng(settings_.baseline.seed * 0x9E3779B97F4A7C15ULL + input.sequence);
  const std::vector<std::uint32_t> enabled = enabled_positions(input, result.selection);
  if (enabled.empty()) return result;  // none enabled (near the given position): no candidates
  std::vector<Eigen::Vector3d> target_points;
  for (const Target& t : input.targets) target_points.push_back(t.position_m);
  const auto ts = Clock::now();
  const OverlapEvaluator overlap(input.model_points, target_points, sensor_, settings_.overlap);
  const int k = settings_.selection.top_k;
  for (int tries = 0; static_cast<int>(result.candidates.size()) < k && tries < 50 * k; ++tries) {
    const std::uint32_t pos = enabled[rng() % enabled.size()];
    const auto views = views_at_center(pos);
    const std::uint32_t v = views.empty() ? pos * space_->orientation_count() + static_cast<std::uint32_t>(rng() % space_->orientation_count())
                                          : views[rng() % views.size()];
    ViewCandidate c = make_candidate(*space_, v);
    if (!input.model_points.empty()) {
      c.overlap_fraction = overlap.fraction(c.T_world_sensor);
      c.overlap_ok = c.overlap_fraction >= settings_.overlap.min_fraction;
    }
    result.candidates.push_back(c);
  }
  result.selection.ms = ms_since(ts);
  count_targets(input, result.candidates, result);
  return result;
}

Expected<PlanResult> NbvPlanner::plan_information_gain(const PlanInput& input, PlanResult result) {
  if (input.map == nullptr) return fail(ErrorCode::kInvalidArgument, "nbv: information gain needs a map");
  std::mt19937_64 rng(settings_.baseline.seed * 0x9E3779B97F4A7C15ULL + input.sequence + 1);
  const std::vector<std::uint32_t> enabled = enabled_positions(input, result.selection);
  if (enabled.empty()) return result;  // none enabled (near the given position): no candidates
  std::vector<Eigen::Vector3d> target_points;
  for (const Target& t : input.targets) target_points.push_back(t.position_m);
  const auto to = Clock::now();
  const OverlapEvaluator overlap(input.model_points, target_points, sensor_, settings_.overlap);
  result.selection.ms = ms_since(to);
  map::VisibilityOptions vo;
  vo.ray_stride = std::max(1, settings_.baseline.ray_stride);
  // Draw every sample first (one generator, so the set does not depend on the thread count), then
  // score them on the search's threads: the ray casts are most of this method's time.
  std::vector<ViewCandidate> scored;
  for (int i = 0; i < settings_.baseline.sample_count; ++i) {
    const std::uint32_t pos = enabled[rng() % enabled.size()];
    const auto views = views_at_center(pos);
    if (views.empty()) continue;
    ViewCandidate c = make_candidate(*space_, views[rng() % views.size()]);
    scored.push_back(c);
  }
  const auto ts = Clock::now();
  parallel_for(thread_count(settings_.search.threads), scored.size(), [&](int, std::size_t i) {
    scored[i].score = static_cast<double>(input.map->count_unknown_visible(scored[i].T_world_sensor, *rays_, vo));
  });
  result.search.total_ms = ms_since(ts);
  std::sort(scored.begin(), scored.end(), [](const ViewCandidate& a, const ViewCandidate& b) {
    return a.score != b.score ? a.score > b.score : a.viewpoint < b.viewpoint;
  });
  const auto tf = Clock::now();
  for (ViewCandidate& c : scored) {
    if (static_cast<int>(result.candidates.size()) >= settings_.selection.top_k) break;
    if (!input.model_points.empty()) {
      ++result.selection.examined;
      c.overlap_fraction = overlap.fraction(c.T_world_sensor);
      c.overlap_ok = c.overlap_fraction >= settings_.overlap.min_fraction;
      if (!c.overlap_ok && settings_.selection.require_overlap) {
        ++result.selection.rejected_overlap;
        continue;
      }
    }
    result.candidates.push_back(c);
  }
  result.selection.ms += ms_since(tf);
  count_targets(input, result.candidates, result);
  return result;
}

}  // namespace vantage::nbv
