// vantage_evaluate: ground-truth quality of a model point cloud (simulation only).
//   vantage_evaluate --scene config/scenes/bunny.yaml --cloud out/model/cloud.ply
// prints coverage (5 mm), scannable coverage and accuracy (mean, p95); --json writes them too.
#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include <chrono>
#include <cstdio>
#include <fstream>

#include "vantage/core/process.hpp"
#include "vantage/evaluator/evaluator.hpp"
#include "vantage/evaluator/reachability.hpp"
#include "vantage/robot/robot.hpp"
#include "vantage/scene/cloud_io.hpp"
#include "vantage/scene/scene.hpp"

using namespace vantage;

namespace {

int run_tool(int argc, char** argv) {
  CLI::App app{"Ground-truth coverage and accuracy of a point cloud model (simulation only)"};
  std::string scene_arg, cloud_path, json_path, gt_path, missed_path;
  evaluator::EvaluatorSettings settings;
  double radius_mm = 5.0;
  bool no_scannable = false, reachable = false, crop_roi = false;
  int seed = 1;
  app.add_option("--scene", scene_arg, "scene file or name (config/scenes/<name>.yaml)")->required();
  app.add_option("--cloud", cloud_path, "model cloud (.ply or .pcd), world frame");
  app.add_option("--samples", settings.samples, "ground-truth points sampled on the object")->check(CLI::Range(1, 10000000));
  app.add_option("--seed", seed, "sampling seed")->check(CLI::NonNegativeNumber);
  app.add_option("--radius-mm", radius_mm, "coverage radius")->check(CLI::PositiveNumber);
  app.add_option("--directions", settings.scannable.directions_per_sphere, "viewpoints per sphere for the scannable mask")
      ->check(CLI::Range(1, 100000));
  app.add_flag("--no-scannable", no_scannable, "skip the scannable mask");
  app.add_flag("--reachable", reachable,
               "scannable only from poses the arm reaches (IK within limits, no self or scene collision)");
  app.add_flag("--crop-roi", crop_roi, "drop cloud points outside the region of interest (raw scans)");
  app.add_option("--json", json_path, "also write the figures as JSON");
  app.add_option("--write-missed", missed_path,
                 "write the scannable ground-truth points the cloud does not cover (PLY): where the model has holes");
  app.add_option("--write-ground-truth", gt_path, "write the ground-truth samples (PLY) and exit unless --cloud");
  CLI11_PARSE(app, argc, argv);
  settings.seed = static_cast<std::uint64_t>(seed);
  settings.coverage_radius_m = radius_mm / 1000.0;
  settings.compute_scannable = !no_scannable;
  if (cloud_path.empty() && gt_path.empty()) {
    std::fprintf(stderr, "vantage_evaluate: give --cloud (or --write-ground-truth)\n");
    return 2;
  }
  const scene::Scene scene = scene::load_scene(scene::resolve_scene_path(scene_arg));
  const auto t0 = std::chrono::steady_clock::now();
  evaluator::ReachabilityFn reach;
  if (reachable && settings.compute_scannable) {
    reach = evaluator::make_arm_reachability(robot::make_arm(scene.setup.robot, scene.setup.file), scene.world);
  }
  const auto created = evaluator::Evaluator::create(scene, settings, reach);
  if (!created) {  // a mesh of the scene the ray caster refuses: bad input
    std::fprintf(stderr, "vantage_evaluate: %s: %s\n", scene.setup.file.c_str(), created.error().message.c_str());
    return 2;
  }
  const evaluator::Evaluator& ev = *created;
  const double setup_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (!gt_path.empty()) {
    if (auto ok = scene::write_ply(gt_path, ev.ground_truth().points); !ok) {
      std::fprintf(stderr, "vantage_evaluate: %s\n", ok.error().message.c_str());
      return 1;
    }
    std::printf("ground truth: %zu points -> %s\n", ev.ground_truth().points.size(), gt_path.c_str());
    if (cloud_path.empty()) return 0;
  }
  auto cloud = scene::read_cloud(cloud_path);
  if (!cloud) {
    std::fprintf(stderr, "vantage_evaluate: %s\n", cloud.error().message.c_str());
    return 1;
  }
  const std::size_t read_points = cloud->size();
  if (crop_roi) {
    std::erase_if(*cloud, [&](const Eigen::Vector3f& p) { return !scene.setup.roi.contains(p.cast<double>()); });
  }
  const evaluator::Report r = ev.evaluate(*cloud);
  const auto& sr = ev.scannable_result();
  std::printf("scene               %s (%s)\n", scene.setup.name.c_str(), scene.setup.file.c_str());
  std::printf("cloud               %s: %zu points%s\n", cloud_path.c_str(), read_points,
              crop_roi ? fmt::format(", {} inside the ROI", r.cloud_points).c_str() : "");
  std::printf("ground truth        %d points on the object (seed %d), radius %.1f mm\n", r.ground_truth_points, seed,
              radius_mm);
  std::printf("coverage            %.2f %%\n", 100.0 * r.coverage);
  if (settings.compute_scannable) {
    std::printf("scannable           %.2f %% of the surface (%d points; viewpoints: %d candidates, %d free, %d %s; setup %.2f s)\n",
                100.0 * r.scannable_fraction, r.scannable_points, sr.viewpoints_total, sr.viewpoints_free,
                sr.viewpoints_reachable, reachable ? "reachable by the arm" : "used (no reachability test)", setup_s);
    std::printf("scannable coverage  %.2f %%\n", 100.0 * r.scannable_coverage);
  }
  std::printf("underside coverage  %.2f %% (%d %spoints facing down: seen only from below)\n", 100.0 * r.underside_coverage,
              r.underside_points, settings.compute_scannable ? "scannable " : "");
  if (!missed_path.empty()) {
    std::vector<Eigen::Vector3f> missed;
    for (std::size_t i = 0; i < r.covered.size(); ++i) {
      const bool scannable = !settings.compute_scannable || ev.scannable()[i];
      if (scannable && !r.covered[i]) missed.push_back(ev.ground_truth().points[i]);
    }
    if (auto ok = scene::write_ply(missed_path, missed); !ok) {
      std::fprintf(stderr, "vantage_evaluate: %s\n", ok.error().message.c_str());
      return 1;
    }
    std::printf("missed              %zu scannable points not covered -> %s\n", missed.size(), missed_path.c_str());
  }
  std::printf("accuracy            mean %.2f mm, p95 %.2f mm, max %.2f mm (%zu points)\n", 1000 * r.accuracy.mean_m,
              1000 * r.accuracy.p95_m, 1000 * r.accuracy.max_m, r.accuracy.count);
  if (!json_path.empty()) {
    std::ofstream j(json_path);
    j << fmt::format(
        "{{\"scene\": \"{}\", \"cloud\": \"{}\", \"cloud_points\": {}, \"ground_truth_points\": {}, "
        "\"radius_m\": {}, \"coverage\": {}, \"scannable_fraction\": {}, \"scannable_coverage\": {}, "
        "\"underside_points\": {}, \"underside_coverage\": {}, "
        "\"accuracy_mean_m\": {}, \"accuracy_p95_m\": {}, \"accuracy_max_m\": {}}}\n",
        scene.setup.name, cloud_path, r.cloud_points, r.ground_truth_points, settings.coverage_radius_m, r.coverage,
        r.scannable_fraction, r.scannable_coverage, r.underside_points, r.underside_coverage, r.accuracy.mean_m, r.accuracy.p95_m, r.accuracy.max_m);
    if (!j) {
      std::fprintf(stderr, "vantage_evaluate: cannot write %s\n", json_path.c_str());
      return 1;
    }
  }
  return 0;
}

}  // namespace

// The one catch ladder (docs/contracts.md, "Exit codes"): nothing this process throws ends in std::terminate.
int main(int argc, char** argv) {
  return vantage::run_main("evaluate", [&] { return run_tool(argc, argv); });
}
