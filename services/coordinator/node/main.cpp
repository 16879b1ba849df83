// vantage_coordinator: the paper's Algorithm 2 over DDS. Drives the scanner, waits for mapping and
// registration, asks nbv for views and motion for paths, moves the arm, and saves the run record
// after every iteration so a stop at any moment leaves what was done on disk.

#include <cstdio>
#include <fmt/format.h>
#include <fstream>

#include "dds_pipeline.hpp"
#include "vantage/coordinator/coordinator.hpp"
#include "vantage/coordinator/report.hpp"
#include "vantage/dds/status_publisher.hpp"
#include "vantage/dds/wait_loop.hpp"
#include "vantage/logging/log.hpp"
#include "vantage/node/runtime.hpp"
#include "vantage/robot/robot.hpp"
#include "vantage/scene/scene.hpp"

using namespace vantage;

int main(int argc, char** argv) {
  CLI::App app{"Vantage coordinator: Algorithm 2 (scan, plan views, plan paths, move) over DDS"};
  node::CommonOptions common;
  node::add_common_options(app, common,
                           {.out = "output folder",
                            .deterministic = "share the compute budget out from fixed figures, not measured times "
                                             "(docs/deterministic.md)"});
  app.get_option("--out")->required();
  std::string method = "paper";
  int max_views = 0;
  coordinator::CoordinatorSettings settings;
  app.add_option("--method", method, "view planner")->check(CLI::IsMember({"paper", "volumetric", "random"}));
  app.add_option("--max-views", max_views, "view budget")->check(CLI::NonNegativeNumber);
  std::string sensor_name;
  app.add_option("--scan-timeout", settings.scan_timeout_s, "seconds a scan (and its map update and registration) may take")
      ->check(CLI::Range(1.0, 3600.0));
  app.add_option("--sensor-name", sensor_name, "the range sensor, for the report");
  app.add_option("--top-k", settings.top_k, "candidates asked per iteration")->capture_default_str();
  app.add_option("--near-radius", settings.near_radius_m,
                 "when no best view is reachable, try views this close to the sensor first, m (0: off)")
      ->check(CLI::Range(0.0, 10.0))
      ->capture_default_str();
  app.add_option("--compute-budget", settings.compute_budget_s,
                 "planning compute an iteration may spend, shared out among its motion requests, s (0: no limit)")
      ->check(CLI::Range(0.0, 60.0))
      ->capture_default_str();
  if (const auto code = node::parse(app, argc, argv)) return *code;
  if (max_views > 0) settings.max_views = max_views;
  settings.deterministic = common.deterministic;
  const std::string run_id = common.run_id.empty() ? "run" : common.run_id;  // the run's id, whoever started it
  const std::filesystem::path& out_dir = common.out;
  auto log = logging::get("coordinator");

  return node::run("coordinator", [&] {
    dds::install_signal_handlers();
    const scene::SceneSetup setup = scene::load_scene_setup(scene::resolve_scene_path(common.scene));
    const kinematics::ArmModel arm = robot::make_arm(setup.robot, setup.file);
    dds::Participant participant(dds::ParticipantOptions().with_name("coordinator").with_domain(common.domain));
    coordinator::DdsPipelineOptions options;
    options.run_id = run_id;
    options.method = method;
    options.out_dir = out_dir;
    coordinator::DdsPipeline pipeline(participant, options, &arm);
    // Its heartbeat says which run it leads; its final kStateStopping (on any exit) ends the run on
    // the hosts that do not run the coordinator (vantage_launch --host-plan).
    dds::StatusPublisher status(participant, "coordinator");
    status.set_run_id(run_id);
    status.set_state(msg::kStateReady, "waiting for the services");

    log->info("waiting for the services on domain {}", participant.domain_id());
    if (auto ok = pipeline.wait_for_services(coordinator::Seconds(30.0)); !ok) {
      log->error("{}", ok.error().describe());
      return dds::stop_requested() ? node::kExitOk : node::kExitRunFailed;
    }
    log->info("ready");
    status.set_state(msg::kStateBusy, "iteration 1: scanning");

    coordinator::ReportInput record;
    record.run_id = run_id;
    record.scene = setup.name;
    record.method = method;
    if (!sensor_name.empty()) record.sensor = sensor_name;
    record.deterministic = settings.deterministic;
    const auto save = [&](const coordinator::RunRecord& run) {
      record.run = run;
      std::filesystem::create_directories(out_dir);
      std::ofstream(out_dir / "run.json") << coordinator::report_json(record) << '\n';
    };

    coordinator::RunRecord partial;
    std::printf("%4s %-11s %7s %6s %9s %8s %8s %8s %8s %8s %8s  %s\n", "iter", "phase", "targets", "views", "coverage",
                "scan_s", "map_s", "reg_s", "nbv_s", "path_s", "plan_s", "note");
    std::fflush(stdout);
    coordinator::Coordinator machine(pipeline, settings, [&](const coordinator::IterationRecord& r) {
      std::printf("%4d %-11s %7d %6d %8.1f%% %8.3f %8.3f %8.3f %8.3f %8.3f %8.3f  %s\n", r.iteration,
                  std::string(coordinator::to_string(r.phase)).c_str(), r.targets, r.iteration, 100 * r.coverage_estimate,
                  r.scan_s, r.map_update_s, r.registration_s, r.nbv_s, r.path_search_s, r.planning_compute_s(),
                  r.note.c_str());
      std::fflush(stdout);
      partial.iterations.push_back(r);
      save(partial);
      status.set_state(msg::kStateBusy, coordinator::progress_line(r, settings.max_views));  // vantage_monitor shows it
    });
    const coordinator::RunRecord run = machine.run();
    save(run);
    status.set_state(msg::kStateBusy, fmt::format("ended after {} views: {}", run.iterations.size(), run.termination));
    if (auto saved = pipeline.save_model_cloud(out_dir / "model" / "views" / "final.ply"); !saved)
      log->warn("the final model cloud was not saved: {}", saved.error().describe());
    std::printf("coordinator: %s after %zu views (%d exploration), %d collisions, %d scans never fused, %.1f s\n",
                run.termination.c_str(), run.iterations.size(), run.exploration_views, run.collisions,
                run.scans_never_fused, run.total_s);
    // 3: the run was cut short by a failure (a collision, a service that did not answer); 4: it
    // ended, but not with a model that grew to its end. The launcher passes both on.
    if (run.aborted && !dds::stop_requested()) return node::kExitRunFailed;
    return run.model_stalled ? node::kExitModelStalled : node::kExitOk;
  });
}
