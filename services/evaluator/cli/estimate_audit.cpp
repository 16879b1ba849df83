// vantage_estimate_audit: the coverage estimate of a finished run against the ground truth (simulation only).
//   vantage_estimate_audit --run-dir out
// Recomputes the estimate the NBV service ends a run with, from the run's own files: the final model
// (model/cloud.ply), the map (map.bt) and the NBV journal (nbv.journal: every scan it took in, at
// its registered pose), replayed through the service's target set and frontier looks. Then it
// splits each part of the estimate by what the ground truth holds in its cells: which "possibly
// unseen" cells hold scannable surface the model misses, and which hold none (the estimate's error).
// The replay looks with every scan at the final map, not at the map of its time: an approximation.
#include <CLI/CLI.hpp>
#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <unordered_map>
#include <unordered_set>

#include "vantage/core/process.hpp"
#include "vantage/evaluator/evaluator.hpp"
#include "vantage/evaluator/reachability.hpp"
#include "vantage/map/octomap_io.hpp"
#include "vantage/nbv/coverage.hpp"
#include "vantage/nbv/targets.hpp"
#include "vantage/robot/robot.hpp"
#include "vantage/scene/cloud_io.hpp"
#include "vantage/scene/scene.hpp"
#include "vantage/sensor_model/scan_journal.hpp"

using namespace vantage;
namespace fs = std::filesystem;

namespace {

// The ground truth per estimate cell: samples in it, scannable ones, scannable ones the model misses.
struct CellTruth {
  int samples = 0, scannable = 0, missed = 0;
};

int fail(const std::string& message) {
  std::fprintf(stderr, "vantage_estimate_audit: %s\n", message.c_str());
  return 2;
}

int run_tool(int argc, char** argv) {
  CLI::App app{"The coverage estimate of a finished run against the ground truth (simulation only)"};
  std::string run_dir, scene_arg;
  nbv::TargetSettings targets_settings;
  app.add_option("--run-dir", run_dir, "the run's output folder (run.json, model/cloud.ply, map.bt, nbv.journal)")->required();
  app.add_option("--scene", scene_arg, "scene file or name (default: the run's)");
  app.add_option("--frontier-max-misses", targets_settings.frontier_max_misses, "looks that give a frontier voxel up (0: never)")
      ->check(CLI::Range(0, 255));
  CLI11_PARSE(app, argc, argv);
  const fs::path dir = run_dir;
  if (scene_arg.empty()) {
    std::ifstream in(dir / "run.json");
    if (!in) return fail((dir / "run.json").string() + ": cannot read it (give --scene)");
    const auto j = nlohmann::json::parse(in, nullptr, false);
    if (j.is_discarded() || !j.contains("scene") || !j["scene"].is_string()) return fail((dir / "run.json").string() + ": no scene name");
    scene_arg = j["scene"].get<std::string>();
  }
  const scene::Scene scene = scene::load_scene(scene::resolve_scene_path(scene_arg));
  auto cloud = scene::read_cloud(dir / "model" / "cloud.ply");
  if (!cloud) return fail(cloud.error().describe());
  map::GridSpec grid;
  grid.origin_m = scene.setup.workspace.origin_m;
  grid.voxel_m = scene.setup.workspace.voxel_m;
  grid.dims = scene.setup.workspace.dims();
  auto map = map::read_octomap(dir / "map.bt", grid);
  if (!map) return fail(map.error().describe());
  auto journal = sensor_model::ScanJournal::read(dir / "nbv.journal");
  if (!journal) return fail(journal.error().describe());

  // The NBV service's state at the end, replayed.
  const auto& r = scene.setup.roi;
  const Eigen::Vector3d h = r.half_extents_m ? *r.half_extents_m : Eigen::Vector3d::Constant(r.radius_m);
  const Eigen::AlignedBox3d roi(r.center_m - h, r.center_m + h);
  nbv::TargetSet targets(targets_settings, roi);
  nbv::FrontierLooks looks(targets_settings.frontier_max_misses, targets_settings.near_occluder_m);
  std::size_t scans = 0;
  for (const auto& s : journal->scans) {
    if (!s.corrected) continue;
    const sensor_model::RayTable rays(s.image.spec);
    if (auto st = targets.add_scan(s.image, rays, *s.corrected); !st) return fail(st.error().describe());
    looks.add_scan(s.image, *s.corrected, map->occupancy(), roi);
    ++scans;
  }
  targets.prune_resolved(map->occupancy());
  std::vector<Eigen::Vector3d> target_points;
  for (const auto& t : targets.targets()) target_points.push_back(t.position_m);
  const double s = targets_settings.spacing_m;
  const auto without = nbv::estimate_coverage(*cloud, target_points, map->occupancy(), roi, s);
  std::vector<Eigen::Vector3d> frontier;
  const auto with = nbv::estimate_coverage(*cloud, target_points, map->occupancy(), roi, s, &looks, &frontier);

  // The truth, per cell.
  auto created = evaluator::Evaluator::create(
      scene, {}, evaluator::make_arm_reachability(robot::make_arm(scene.setup.robot, scene.setup.file), scene.world));
  if (!created) return fail(created.error().describe());
  const evaluator::Evaluator& ev = *created;
  const evaluator::Report rep = ev.evaluate(*cloud);
  const auto cell_key = [s](const Eigen::Vector3d& p) { return nbv::coverage_cell_key(p, s); };
  std::unordered_map<std::uint64_t, CellTruth> truth;
  for (std::size_t i = 0; i < ev.ground_truth().points.size(); ++i) {
    CellTruth& c = truth[cell_key(ev.ground_truth().points[i].cast<double>())];
    ++c.samples;
    if (ev.scannable()[i]) {
      ++c.scannable;
      c.missed += !rep.covered[i];
    }
  }
  std::unordered_set<std::uint64_t> modelled;
  for (const auto& p : *cloud)
    if (roi.contains(p.cast<double>())) modelled.insert(cell_key(p.cast<double>()));
  // What the truth holds in the cells of `cells` that no model point is in (those the estimate counts).
  const auto split = [&](const std::vector<Eigen::Vector3d>& cells) {
    int none = 0, unscannable = 0, missed = 0;
    std::unordered_set<std::uint64_t> seen;
    for (const auto& p : cells) {
      if (modelled.contains(cell_key(p)) || !seen.insert(cell_key(p)).second) continue;
      const auto it = truth.find(cell_key(p));
      if (it == truth.end() || it->second.samples == 0) ++none;
      else if (it->second.missed > 0) ++missed;
      else if (it->second.scannable == 0) ++unscannable;
    }
    return fmt::format("{} hold scannable surface the model misses, {} only surface no arm pose sees, {} no surface", missed, unscannable, none);
  };
  std::printf("run                 %s (%s), %zu journalled scans replayed\n", dir.string().c_str(), scene.setup.name.c_str(), scans);
  std::printf("truth               %.1f %% of the scannable surface (5 mm)\n", 100.0 * rep.scannable_coverage);
  std::printf("estimate            %.1f %% without frontier looks, %.1f %% with (%d misses)\n", 100.0 * without.value(),
              100.0 * with.value(), targets_settings.frontier_max_misses);
  std::printf("  model cells       %zu\n", with.model_cells);
  std::printf("  target cells      %zu: %s\n", with.target_cells, split(target_points).c_str());
  std::printf("  frontier cells    %zu counted (%zu given up): %s\n", with.frontier_cells, with.given_up_cells, split(frontier).c_str());
  std::printf("  map-only cells    %zu\n", with.map_only_cells);
  int missed_cells = 0, missed_unmodelled = 0;
  for (const auto& [key, c] : truth)
    if (c.missed > 0) {
      ++missed_cells;
      missed_unmodelled += !modelled.contains(key);
    }
  std::printf("missed surface      %d cells hold scannable surface the model misses, %d of them without a model point\n",
              missed_cells, missed_unmodelled);
  return 0;
}

}  // namespace

// The one catch ladder (docs/contracts.md, "Exit codes"): nothing this process throws ends in std::terminate.
int main(int argc, char** argv) {
  return vantage::run_main("estimate_audit", [&] { return run_tool(argc, argv); });
}
