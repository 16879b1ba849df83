// vantage_report: turns a run folder into the run report. Simulation only: it reads the scene's
// ground truth (like the evaluator, which it uses) to put ground-truth coverage and accuracy
// beside the model-only estimate. Reads run.json (the coordinator's record), the per-scan model
// clouds, the final model, processes.json and the recording's summary (run.mcap); writes
// report.json and report.html. The 3D view takes the scene's supports and obstacles, the arm at
// each scan, the model coloured by the view that first held each point, the map's unknown space
// near the object and, as the evaluator, the ground truth the model missed.

#include <CLI/CLI.hpp>
#include <cstdio>
#include <fmt/format.h>
#include <fmt/ranges.h>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "vantage/coordinator/report.hpp"
#include "vantage/core/process.hpp"
#include "vantage/evaluator/evaluator.hpp"
#include "vantage/evaluator/reachability.hpp"
#include "vantage/logging/log.hpp"
#include "vantage/map/octomap_io.hpp"
#include "vantage/mcap/reader.hpp"
#include "vantage/report/assets.hpp"
#include "vantage/robot/robot.hpp"
#include "vantage/scene/cloud_io.hpp"
#include "vantage/scene/scene.hpp"

using namespace vantage;
namespace fs = std::filesystem;

namespace {

std::string read_text(const fs::path& file) {
  std::ifstream in(file);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

// Voxels whose cube is this small carry the model's points and the ground truth in the 3D view.
constexpr double kPointCell_m = 0.003;
constexpr std::size_t kMaxModelPoints = 60000;
constexpr std::size_t kMaxMissedPoints = 30000;
constexpr std::size_t kMaxUnknownVoxels = 30000;

// The scene, the arm along the run and the sensor's path (the model and ground-truth parts are
// added where the clouds are read).
coordinator::View3D scene_view(const scene::Scene& scene, const kinematics::ArmModel& arm,
                               const coordinator::RunRecord& run) {
  coordinator::View3D view;
  view.center_m = scene.setup.roi.center_m;
  view.radius_m = scene.setup.roi.radius_m;
  for (const auto& b : scene.world.obstacles) {
    view.bodies.push_back({b.name, b.kind == scene::BodyKind::kSupport ? "support" : "obstacle",
                           coordinator::decimate_mesh(b.mesh_world, 0.01, 20000)});
  }
  for (int f = 0; f < kinematics::ArmModel::kNumFrames; ++f) {
    view.links.push_back({arm.frame_names().at(static_cast<std::size_t>(f)), "link",
                          coordinator::decimate_mesh(arm.shape(f).mesh, 0.004, 3000)});
  }
  // Each scan is taken where the motion of the iteration before left the arm (the first at the start).
  kinematics::Joints q = robot::initial_joints(scene.setup.robot);
  const auto joints_of = [](const coordinator::Joints& a) { return kinematics::Joints(Eigen::Map<const kinematics::Joints>(a.data())); };
  std::vector<geometry::Pose> poses;
  for (const auto& it : run.iterations) {
    arm.link_poses(q, poses);
    view.link_poses.push_back(poses);
    view.scan_poses.push_back(arm.forward(q));
    std::vector<Eigen::Vector3f> path;
    if (it.moved && !it.trajectory.points.empty()) {
      // The trajectory's waypoints, each segment cut in joint space so the path follows the arm.
      kinematics::Joints from = q;
      const std::size_t steps = std::max<std::size_t>(1, 60 / it.trajectory.points.size());
      path.push_back(arm.forward(from).translation().cast<float>());
      for (const auto& point : it.trajectory.points) {
        const kinematics::Joints to = joints_of(point);
        for (std::size_t k = 1; k <= steps; ++k) {
          const double t = static_cast<double>(k) / static_cast<double>(steps);
          path.push_back(arm.forward(from + t * (to - from)).translation().cast<float>());
        }
        from = to;
      }
      q = from;
    }
    view.sensor_path.push_back(std::move(path));
  }
  return view;
}

// Unknown voxels near the object that border known free space: the surface of what the run never
// saw (the object's inside, walled by occupied voxels, is left out).
std::vector<Eigen::Vector3f> unknown_near_object(const map::ProbabilisticMap& map, const scene::RegionOfInterest& roi) {
  const map::OccupancyMap& occ = map.occupancy();
  const map::GridSpec& g = occ.spec();
  const Eigen::Vector3d half = roi.half_extents_m ? (*roi.half_extents_m * 1.3).eval()
                                                  : Eigen::Vector3d::Constant(roi.radius_m * 1.3);
  const Eigen::Vector3i lo = g.key_at(roi.center_m - half - Eigen::Vector3d::Constant(0.05)).cwiseMax(1);
  const Eigen::Vector3i hi = g.key_at(roi.center_m + half + Eigen::Vector3d::Constant(0.05)).cwiseMin(g.dims - Eigen::Vector3i::Ones() * 2);
  std::vector<Eigen::Vector3f> out;
  for (int z = lo.z(); z <= hi.z(); ++z)
    for (int y = lo.y(); y <= hi.y(); ++y)
      for (int x = lo.x(); x <= hi.x(); ++x) {
        const Eigen::Vector3i key(x, y, z);
        if (occ.at_index(g.index(key)) != map::Occupancy::kUnknown) continue;
        bool borders_free = false;
        for (int a = 0; a < 3 && !borders_free; ++a)
          for (const int d : {-1, 1}) {
            Eigen::Vector3i n = key;
            n[a] += d;
            if (occ.at_index(g.index(n)) == map::Occupancy::kFree) borders_free = true;
          }
        if (borders_free) out.push_back(g.center(key).cast<float>());
      }
  return out;
}

}  // namespace

namespace {

int run_tool(int argc, char** argv) {
  CLI::App app{"Vantage run report: ground-truth evaluation of a run folder, JSON and HTML"};
  std::string scene_arg, run_dir;
  bool no_scannable = false;
  app.add_option("--scene", scene_arg, "scene file or name (default: the run's scene, by the name in run.json); must be the run's");
  app.add_option("--run-dir", run_dir, "the run's output folder (holds run.json)")->required()->check(CLI::ExistingDirectory);
  app.add_flag("--no-scannable", no_scannable, "skip the scannable-surface mask (faster)");
  CLI11_PARSE(app, argc, argv);
  auto log = logging::get("report");
  const fs::path dir = run_dir;

  if (!fs::exists(dir / "run.json")) {
    log->error("{}: no run.json: the coordinator did not record a run", dir.string());
    return 2;
  }
  auto input = coordinator::parse_report_json(read_text(dir / "run.json"));
  if (!input) {
    log->error("{}: {}", (dir / "run.json").string(), input.error().describe());
    return 2;
  }
  // The ground truth must be the run's own: another scene's would overwrite a good report with 0 %.
  if (scene_arg.empty()) scene_arg = input->scene;
  const scene::Scene scene = scene::load_scene(scene::resolve_scene_path(scene_arg));
  if (scene.setup.name != input->scene) {
    log->error("{}: the run is of scene '{}', not '{}' (--scene {}): give the run's scene", (dir / "run.json").string(),
               input->scene, scene.setup.name, scene_arg);
    return 2;
  }
  const kinematics::ArmModel arm = robot::make_arm(scene.setup.robot, scene.setup.file);
  // Scannable: seen from some pose the arm can take (IK within limits, any roll, no collision with
  // itself or the scene; whether a path exists is not asked).
  const evaluator::ReachabilityFn reachable = evaluator::make_arm_reachability(arm, scene.world);
  evaluator::EvaluatorSettings settings;
  settings.compute_scannable = !no_scannable;
  log->info("sampling the ground truth of {} ({} points){}", scene.setup.name, settings.samples,
            settings.compute_scannable ? " and its scannable part" : "");
  const auto created = evaluator::Evaluator::create(scene, settings, reachable);
  if (!created) {
    log->error("{}: {}", scene.setup.file.string(), created.error().describe());
    return 2;
  }
  const evaluator::Evaluator& evaluator = *created;

  const auto sample = [&](const evaluator::Report& r) {
    coordinator::GroundTruthSample g;
    g.coverage = r.coverage;
    g.scannable_coverage = settings.compute_scannable ? r.scannable_coverage : r.coverage;
    g.accuracy_mean_m = r.accuracy.mean_m;
    g.accuracy_p95_m = r.accuracy.p95_m;
    g.accuracy_far_fraction = r.accuracy.far_fraction;
    g.underside_points = r.underside_points;
    g.underside_coverage = r.underside_coverage;
    return g;
  };
  coordinator::View3D view = scene_view(scene, arm, input->run);
  std::optional<std::vector<Eigen::Vector3f>> final_model;
  for (const fs::path& final_cloud : {dir / "model" / "cloud.ply", dir / "model" / "views" / "final.ply"}) {
    if (auto cloud = scene::read_cloud(final_cloud)) {
      final_model = std::move(*cloud);
      break;
    }
  }
  if (final_model) view.model_points = coordinator::decimate_points(*final_model, kPointCell_m, kMaxModelPoints);
  coordinator::FirstSeen first_seen(view.model_points, kPointCell_m);
  input->ground_truth.clear();
  for (const auto& it : input->run.iterations) {
    auto cloud = scene::read_cloud(dir / "model" / "views" / fmt::format("after_scan_{:03d}.ply", it.scan_sequence));
    input->ground_truth.push_back(cloud ? std::optional(sample(evaluator.evaluate(*cloud))) : std::nullopt);
    if (cloud) first_seen.add_view(static_cast<std::uint16_t>(std::clamp(it.iteration, 1, 65535)), *cloud);
  }
  view.first_view = first_seen.views();
  // The final model (the registration service's) is what the last entry reports, when present;
  // it is also measured after registration to the object (the protocol's accuracy).
  if (final_model && !input->ground_truth.empty()) {
    const auto& cloud = final_model;
    const evaluator::Report final_report = evaluator.evaluate(*cloud);
    input->ground_truth.back() = sample(final_report);
    std::vector<Eigen::Vector3f> missed;
    for (std::size_t i = 0; i < final_report.covered.size(); ++i) {
      const bool scannable = !settings.compute_scannable || evaluator.scannable()[i];
      if (scannable && !final_report.covered[i]) missed.push_back(evaluator.ground_truth().points[i]);
    }
    view.missed_points = coordinator::decimate_points(missed, kPointCell_m, kMaxMissedPoints);
    const auto [a, r] = evaluator.evaluate_registered(*cloud);
    input->registered = coordinator::RegisteredModel{sample(r), a.translation_m, a.rotation_rad};
  }
  if (const fs::path map_file = dir / "map.bt"; fs::exists(map_file)) {
    map::GridSpec grid;
    grid.origin_m = scene.setup.workspace.origin_m;
    grid.voxel_m = scene.setup.workspace.voxel_m;
    grid.dims = scene.setup.workspace.dims();
    if (auto map = map::read_octomap(map_file, grid)) {
      const auto unknown = unknown_near_object(*map, scene.setup.roi);
      view.unknown_voxels = coordinator::decimate_points(unknown, grid.voxel_m * 0.99, kMaxUnknownVoxels);
      // Decimation coarsens the cells: each drawn voxel as big as the space it stands for.
      view.unknown_voxel_m =
          view.unknown_voxels.empty()
              ? grid.voxel_m
              : grid.voxel_m * std::max(1.0, std::cbrt(static_cast<double>(unknown.size()) /
                                                       static_cast<double>(view.unknown_voxels.size())));
    } else {
      log->warn("{}: the 3D view has no unknown space: {}", map_file.string(), map.error().describe());
    }
  }
  std::printf("3D view: %zu model points, %zu unknown voxels, %zu ground-truth points missed (decimated)\n",
              view.model_points.size(), view.unknown_voxels.size(), view.missed_points.size());
  input->view = std::move(view);
  // Scans from beneath the object, looking up: each iteration's scan is taken where the one
  // before moved the sensor.
  {
    const auto& its = input->run.iterations;
    std::vector<int> looking_up;  // the iterations whose scan looked up
    std::vector<Eigen::Vector3d> from;
    for (std::size_t k = 0; k + 1 < its.size(); ++k) {
      if (its[k].moved && its[k].T_world_view.linear()(2, 2) > 0.0) {
        looking_up.push_back(its[k + 1].iteration);
        from.push_back(its[k].T_world_view.translation());
      }
    }
    const auto under = evaluator::beneath(scene.world.object.mesh_world, from);
    if (!under) {
      log->error("{}", under.error().describe());
      return 1;
    }
    input->scans_beneath.emplace();
    for (std::size_t i = 0; i < under->size(); ++i)
      if ((*under)[i]) input->scans_beneath->push_back(looking_up[i]);
  }
  if (const auto mesh_file = dir / "model" / "mesh.ply"; fs::exists(mesh_file)) {
    if (auto mesh = scene::read_ply_mesh(mesh_file)) {
      // Mesh coverage: sample the mesh's triangles like the ground truth and measure the same way.
      const auto on_mesh = evaluator::sample_surface(*mesh, 20000, 7);
      const auto r = evaluator.evaluate(on_mesh.points);
      std::printf("mesh: %zu triangles, ground-truth coverage %.1f %%\n", mesh->size(), 100 * r.coverage);
      for (const auto& [name, dir3] : {std::pair{"front", Eigen::Vector3d(1, 0.3, -0.4)},
                                       std::pair{"side", Eigen::Vector3d(-0.3, 1, -0.4)},
                                       std::pair{"top", Eigen::Vector3d(0.1, 0.1, -1)}}) {
        input->pictures.emplace_back(fmt::format("model mesh, {} view", name),
                                     coordinator::render_mesh(*mesh, dir3, 360, 300));
      }
    } else {
      std::fprintf(stderr, "vantage_report: the mesh is left out: %s\n", mesh.error().message.c_str());
    }
  }
  if (input->pictures.empty()) {
    for (const fs::path& cloud_file : {dir / "model" / "cloud.ply", dir / "model" / "views" / "final.ply"}) {
      if (auto cloud = scene::read_cloud(cloud_file)) {
        input->pictures.emplace_back("model point cloud", coordinator::render_points(*cloud, {1, 0.3, -0.4}, 360, 300));
        break;
      }
    }
  }
  input->pictures.emplace_back("ground truth (the object's mesh)",
                               coordinator::render_mesh(scene.world.object.mesh_world, {1, 0.3, -0.4}, 360, 300));
  if (fs::exists(dir / "processes.json")) {  // the launcher's record of how each process ended
    try {
      for (const auto& p : nlohmann::json::parse(read_text(dir / "processes.json"))) {
        input->processes.push_back({p.at("name").get<std::string>(), p.at("exit_code").get<int>(),
                                    p.at("clean").get<bool>(), p.value("restarts", 0)});
      }
    } catch (const nlohmann::json::exception& e) {
      log->warn("{}: {}", (dir / "processes.json").string(), e.what());
    }
  }
  // The recording: its size and counts from the summary's Statistics (by recovery when cut short).
  input->recording.reset();
  if (const fs::path mcap_file = dir / "run.mcap"; fs::exists(mcap_file)) {
    coordinator::RecordingSummary summary;
    summary.file = "run.mcap";
    summary.bytes = fs::file_size(mcap_file);
    if (auto reader = mcap::Reader::open(mcap_file)) {
      const auto& stats = reader->statistics();
      summary.messages = stats.message_count;
      summary.channels = static_cast<std::uint32_t>(reader->channels().size());
      summary.complete = !reader->info().truncated;
      if (reader->info().truncated) summary.problem = reader->info().reason;
      for (const auto& [id, channel] : reader->channels()) {
        const auto it = stats.channel_message_counts.find(id);
        summary.topics.emplace_back(channel.topic, it == stats.channel_message_counts.end() ? 0 : it->second);
      }
    } else {
      summary.complete = false;
      summary.problem = reader.error().message;
      log->warn("{}: {}", mcap_file.string(), reader.error().message);
    }
    std::printf("recording: %s, %.1f MB, %llu messages on %u channels%s\n", mcap_file.c_str(),
                static_cast<double>(summary.bytes) / 1e6, static_cast<unsigned long long>(summary.messages),
                summary.channels, summary.complete ? "" : (" (" + summary.problem + ")").c_str());
    input->recording = summary;
  }
  input->outputs.clear();
  for (const auto& [label, rel] : {std::pair{"point cloud (PLY)", "model/cloud.ply"},
                                   std::pair{"point cloud (PCD)", "model/cloud.pcd"},
                                   std::pair{"mesh", "model/mesh.ply"}, std::pair{"workspace map (octovis)", "map.bt"},
                                   std::pair{"run record", "run.json"}, std::pair{"recording (MCAP)", "run.mcap"},
                                   std::pair{"logs", "logs/"}}) {
    if (fs::exists(dir / rel)) input->outputs.emplace_back(label, rel);
  }
  if (auto ok = coordinator::write_report(*input, dir, {report::style_sheet(), report::view_script()}); !ok) {
    log->error("{}", ok.error().describe());
    return 1;
  }
  if (!input->ground_truth.empty() && input->ground_truth.back()) {
    const auto& g = *input->ground_truth.back();
    std::printf("ground truth: coverage %.1f %% of the surface, %.1f %% of the scannable surface; accuracy mean %.2f mm, p95 %.2f mm, "
                "%.3f %% of the points more than 5 mm off\n",
                100 * g.coverage, 100 * g.scannable_coverage, 1000 * g.accuracy_mean_m, 1000 * g.accuracy_p95_m,
                100 * g.accuracy_far_fraction);
    if (g.underside_points > 0)
      std::printf("ground truth: %.1f %% of the %d scannable surface points facing down (seen only from below)\n",
                  100 * g.underside_coverage, g.underside_points);
  }
  if (input->registered) {
    const auto& g = input->registered->quality;
    std::printf("ground truth, the model registered to the object (%.1f mm, %.2f deg off as a whole): coverage %.1f %%, "
                "%.1f %% of the scannable surface, %.1f %% facing down; accuracy mean %.2f mm, p95 %.2f mm\n",
                1000 * input->registered->offset_m, input->registered->offset_rad * 180.0 / 3.14159265358979,
                100 * g.coverage, 100 * g.scannable_coverage, 100 * g.underside_coverage, 1000 * g.accuracy_mean_m,
                1000 * g.accuracy_p95_m);
  }
  const auto& under = *input->scans_beneath;
  std::printf("ground truth: %zu scans from beneath the object, looking up%s\n", under.size(),
              under.empty() ? "" : fmt::format(" (iterations {})", fmt::join(under, " ")).c_str());
  std::printf("report: %s\n", (dir / "report.html").c_str());
  return 0;
}

}  // namespace

// The one catch ladder (docs/contracts.md, "Exit codes"): nothing this process throws ends in std::terminate.
int main(int argc, char** argv) {
  return vantage::run_main("report", [&] { return run_tool(argc, argv); });
}
