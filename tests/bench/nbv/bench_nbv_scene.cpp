// The NBV search on realistic input: a scene (default the bunny) scanned by the simulated URG-04LX
// (sensor_sim) from a few views, integrated into the map (mapping library), targets and normals
// from those scans (nbv core), then the full 4.19 M viewpoint search against the brute-force
// reference on a random subset, the selection with overlap, and the baselines. The ground truth is
// read only to simulate the scans, as sensor_sim does; nothing downstream sees it.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <random>
#include <string>

#include "vantage/map/probabilistic_map.hpp"
#include "vantage/map/scan_integrator.hpp"
#include "vantage/nbv/planner.hpp"
#include "vantage/scene/scene.hpp"
#include "vantage/sensor_sim/scanner.hpp"

using namespace vantage;
using Clock = std::chrono::steady_clock;

namespace {
double ms(Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double, std::milli>(b - a).count(); }
double cpu_ms() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) * 1e3 + static_cast<double>(ts.tv_nsec) * 1e-6;
}
}  // namespace

int main(int argc, char** argv) {
  std::string scene_name = "bunny";
  int views = 3, threads = 0;
  std::size_t subset_n = 20000;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--scene") && i + 1 < argc) scene_name = argv[++i];
    else if (!std::strcmp(argv[i], "--views") && i + 1 < argc) views = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--threads") && i + 1 < argc) threads = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--subset") && i + 1 < argc) subset_n = static_cast<std::size_t>(std::atol(argv[++i]));
  }
  const scene::Scene sc = scene::load_scene(scene::resolve_scene_path(scene_name));
  const auto& setup = sc.setup;
  sensor_sim::NoiseSettings noise;
  noise.enabled = setup.sensor.noise.enabled;
  noise.seed = setup.sensor.noise.seed;
  sensor_sim::Scanner scanner(setup.sensor.spec, noise);
  if (auto ok = scanner.caster().add_static(sc.world.merged()); !ok) {
    std::printf("scene: %s\n", ok.error().message.c_str());
    return 1;
  }
  map::GridSpec grid;
  grid.origin_m = setup.workspace.origin_m;
  grid.voxel_m = setup.workspace.voxel_m;
  grid.dims = setup.workspace.dims();
  map::ProbabilisticMap pmap(grid);
  map::ScanIntegrator integrator;
  const Eigen::Vector3d c = setup.roi.center_m;
  const Eigen::Vector3d h = setup.roi.half_extents_m ? *setup.roi.half_extents_m : Eigen::Vector3d::Constant(setup.roi.radius_m);
  const Eigen::AlignedBox3d roi(c - h, c + h);
  nbv::TargetSet targets(nbv::TargetSettings{}, roi);
  std::vector<Eigen::Vector3f> model;
  std::printf("scene %s: %d views at 0.5 m, 35 deg elevation, around the ROI centre (%.2f %.2f %.2f)\n", setup.name.c_str(),
              views, c.x(), c.y(), c.z());
  std::printf("%5s %10s %8s %8s %9s %9s\n", "view", "az_deg", "hits", "added", "removed", "targets");
  for (int v = 0; v < views; ++v) {
    const double az = std::numbers::pi + v * 2.0 * std::numbers::pi / std::max(views, 3) * (v % 2 ? 1 : -1) * 0.5;
    const double el = 35.0 * std::numbers::pi / 180.0;
    const Eigen::Vector3d o = c + 0.5 * Eigen::Vector3d(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
    const geometry::Pose T = geometry::look_along(o, c - o, 0.0);
    sensor_sim::ReportedState reported;
    reported.sequence = static_cast<std::uint64_t>(v + 1);
    reported.T_world_sensor = T;
    auto img = scanner.scan(T, reported, {});
    if (!img) {
      std::printf("scan: %s\n", img.error().message.c_str());
      return 1;
    }
    if (auto r = integrator.integrate(pmap, *img); !r) {
      std::printf("integrate: %s\n", r.error().message.c_str());
      return 1;
    }
    auto st = targets.add_scan(*img, scanner.rays(), T);
    std::size_t hits = 0;
    for (const auto& p : sensor_model::to_points(*img, scanner.rays())) {
      ++hits;
      if (roi.contains(p.point.cast<double>())) model.push_back(p.point);
    }
    std::printf("%5d %10.0f %8zu %8zu %9zu %9zu\n", v + 1, az * 180 / std::numbers::pi, hits, st ? st->added : 0,
                st ? st->removed_seen : 0, targets.size());
  }
  const map::OccupancyMap& m = pmap.occupancy();
  const std::size_t pruned = targets.prune_resolved(m);
  std::printf("map v%llu: %zu occupied, %zu unknown voxels; %zu targets resolved by the map; %zu targets, %zu model points\n",
              static_cast<unsigned long long>(m.version()), m.count(map::Occupancy::kOccupied), m.count(map::Occupancy::kUnknown),
              pruned, targets.size(), model.size());

  nbv::PlannerSettings ps;
  ps.search.threads = threads;
  nbv::NbvPlanner planner(c, setup.sensor.spec, ps);
  planner.restrict_positions(setup.workspace.box());
  nbv::PlanInput in;
  in.targets = targets.mutable_targets();
  in.map = &m;
  in.model_points = model;
  // warm-up (grid build, page faults), then measured
  (void)planner.plan(in);
  const double c0 = cpu_ms();
  auto r = planner.plan(in);
  const double c1 = cpu_ms();
  if (!r) {
    std::printf("plan: %s\n", r.error().message.c_str());
    return 1;
  }
  std::printf("\npaper's search on %zu targets (%zu PCA normals, %zu fallback), %llu viewpoints (%u enabled positions):\n",
              r->targets_used, r->normals.pca, r->normals.fallback,
              static_cast<unsigned long long>(planner.space().size()), planner.space().enabled_position_count());
  std::printf("  normals %.1f ms, search %.1f ms (caps %.1f, count %.1f; %llu cap positions, %llu rays, %llu occluded, %llu increments), "
              "selection+overlap %.1f ms, total %.1f ms wall, %.1f ms CPU\n",
              r->normals_ms, r->search.total_ms, r->search.caps_ms, r->search.count_ms,
              static_cast<unsigned long long>(r->search.cap_positions), static_cast<unsigned long long>(r->search.occlusion_rays),
              static_cast<unsigned long long>(r->search.occluded), static_cast<unsigned long long>(r->search.increments),
              r->selection.ms, r->total_ms, c1 - c0);
  std::printf("  top candidates: count, overlap, position\n");
  for (std::size_t i = 0; i < std::min<std::size_t>(5, r->candidates.size()); ++i) {
    const auto& cand = r->candidates[i];
    std::printf("    %4u  %.2f  (%.2f %.2f %.2f)\n", cand.count, cand.overlap_fraction, cand.position_m.x(),
                cand.position_m.y(), cand.position_m.z());
  }

  // brute force on a random subset with the map's exact DDA, same targets and normals
  std::vector<nbv::SearchTarget> st;
  for (const auto& t : targets.targets()) st.push_back({t.position_m, t.normal});
  nbv::SearchSettings ss = planner.settings().search;
  ss.threads = threads;
  nbv::NbvSearch search(planner.space(), ss);
  const nbv::OcclusionGrid og = nbv::OcclusionGrid::from_map(m, ss.occlusion.unknown_blocks);
  std::vector<std::uint32_t> counts;
  auto s = search.run(st, &og, counts);
  std::mt19937 rng(11);
  std::vector<std::uint32_t> subset(subset_n);
  for (auto& v : subset) v = static_cast<std::uint32_t>(rng() % planner.space().size());
  auto blocked = [&](const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
    const auto q = m.segment(a, b);
    return q == map::VolumeStatus::kOccupied || (ss.occlusion.unknown_blocks && q == map::VolumeStatus::kUnknown);
  };
  const auto b0 = Clock::now();
  const auto bf = search.brute_force(st, subset, blocked);
  const double bf_ms = ms(b0, Clock::now());
  std::size_t differ = 0, nonzero = 0;
  for (std::size_t i = 0; i < subset_n; ++i) {
    differ += bf[i] != counts[subset[i]];
    nonzero += bf[i] > 0;
  }
  const double bf_full_s = bf_ms / 1000.0 * static_cast<double>(planner.space().size()) / static_cast<double>(subset_n);
  std::printf("brute force: %zu viewpoints in %.0f ms (%.1f us each; %zu see a target) -> %.1f s for all; ratio %.0fx; "
              "counts differ at %zu of %zu\n",
              subset_n, bf_ms, bf_ms * 1000 / static_cast<double>(subset_n), nonzero, bf_full_s, bf_full_s * 1000 / s->total_ms,
              differ, subset_n);

  for (nbv::Method method : {nbv::Method::kRandom, nbv::Method::kVolumetric}) {
    auto b = planner.plan(in, method);
    if (!b) {
      std::printf("%s: %s\n", std::string(nbv::to_string(method)).c_str(), b.error().message.c_str());
      continue;
    }
    std::uint32_t best_count = 0;
    for (const auto& cand : b->candidates) best_count = std::max(best_count, cand.count);
    std::printf("baseline %-16s %.1f ms, first candidate: score %.0f, %u targets, overlap %.2f; best of %zu: %u targets (paper's best: %u)\n",
                std::string(nbv::to_string(method)).c_str(), b->total_ms,
                b->candidates.empty() ? 0.0 : b->candidates.front().score,
                b->candidates.empty() ? 0U : b->candidates.front().count,
                b->candidates.empty() ? 0.0 : b->candidates.front().overlap_fraction, b->candidates.size(), best_count,
                r->candidates.empty() ? 0U : r->candidates.front().count);
  }
  return differ <= subset_n / 1000 ? 0 : 1;
}
