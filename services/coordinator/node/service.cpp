#include "service.hpp"

#include <fmt/format.h>

#include <cstdio>

#include "dds_pipeline.hpp"
#include "vantage/coordinator/report.hpp"
#include "vantage/core/files.hpp"
#include "vantage/dds/convert.hpp"
#include "vantage/dds/status_publisher.hpp"
#include "vantage/dds/status_names.hpp"
#include "vantage/dds/wait_loop.hpp"
#include "vantage/logging/log.hpp"
#include "vantage/robot/robot.hpp"

namespace vantage::coordinator {

node::CommonHelp Service::help() {
  return {.out = "output folder",
          .deterministic = "share the compute budget out from fixed figures, not measured times (docs/deterministic.md)"};
}

void Service::add_flags(CLI::App& app) {
  app.get_option("--out")->required();
  app.add_option("--method", method, "view planner: paper, volumetric or random")
      ->check(CLI::Validator(view_method_problem, "METHOD"));
  app.add_option("--max-views", max_views, "view budget")->check(CLI::NonNegativeNumber);
  app.add_option("--scan-timeout", settings.scan_timeout_s, "seconds a scan (and its map update and registration) may take")
      ->check(CLI::Range(1.0, 3600.0));
  app.add_option("--sensor-name", sensor_name, "the range sensor, for the report");
  app.add_flag("--continue", continue_run,
               "go on with the run of <out>/run.json (the launcher and the systemd unit give it when they start a "
               "coordinator that died again): once the arm is at rest, from the iteration after its last recorded one");
  app.add_option("--top-k", settings.top_k, "candidates asked per iteration")->capture_default_str();
  app.add_option("--near-radius", settings.near_radius_m,
                 "when no best view is reachable, try views this close to the sensor first, m (0: off)")
      ->check(CLI::Range(0.0, 10.0))
      ->capture_default_str();
  app.add_option("--compute-budget", settings.compute_budget_s,
                 "planning compute an iteration may spend, shared out among its motion requests, s (0: no limit)")
      ->check(CLI::Range(0.0, 60.0))
      ->capture_default_str();
}

namespace {

// The progress table on stdout: one line per iteration (the launcher shows it).
void print_header() {
  std::printf("%4s %-11s %7s %6s %9s %8s %8s %8s %8s %8s %8s  %s\n", "iter", "phase", "targets", "views", "coverage", "scan_s",
              "map_s", "reg_s", "nbv_s", "path_s", "plan_s", "note");
  std::fflush(stdout);
}

void print_iteration(const IterationRecord& r) {
  std::printf("%4d %-11s %7d %6d %8.1f%% %8.3f %8.3f %8.3f %8.3f %8.3f %8.3f  %s\n", r.iteration,
              std::string(to_string(r.phase)).c_str(), r.targets, r.iteration, 100 * r.coverage_estimate, r.scan_s,
              r.map_update_s, r.registration_s, r.nbv_s, r.path_search_s, r.planning_compute_s(), r.note.c_str());
  std::fflush(stdout);
}

// What a coordinator started again goes on from: the run of <out>/run.json (none: the one before
// it died before it recorded an iteration). Its next scan sequence is found once the services are
// seen (continue_after).
std::optional<Resume> read_earlier_run(const std::filesystem::path& out_dir, const std::string& run_id) {
  const std::filesystem::path file = out_dir / "run.json";
  Resume resume;
  if (!std::filesystem::exists(file)) return resume;
  auto text = read_whole_file(file);
  if (!text) throw ConfigError(fmt::format("--continue: {}", text.error().describe()));
  auto earlier = parse_report_json(*text);
  if (!earlier) throw ConfigError(fmt::format("--continue: {}: {}", file.string(), earlier.error().describe()));
  if (earlier->run_id != run_id)
    throw ConfigError(fmt::format("--continue: {} is the record of run '{}', not of run '{}'", file.string(), earlier->run_id, run_id));
  resume.done = std::move(earlier->run);
  return resume;
}

// The next scan's sequence past every one a process can have taken: the last recorded plus two
// (the scan of the iteration in flight may have been taken, and mapping refuses a sequence
// twice), and past what any service reports having processed.
std::uint64_t next_scan_sequence(const RunRecord& done, std::uint64_t reported) {
  const std::uint64_t recorded = done.iterations.empty() ? 0 : done.iterations.back().scan_sequence;
  return std::max(recorded + 2, reported + 1);
}

// 3: the run was cut short by a failure (a collision, a service that did not answer); 4: it
// ended, but not with a model that grew to its end. The launcher passes both on.
int exit_code(const RunRecord& run) {
  if (run.aborted && !dds::stop_requested()) return node::kExitRunFailed;
  return run.model_stalled ? node::kExitModelStalled : node::kExitOk;
}

}  // namespace

int Service::run(const node::CommonOptions& common) {
  auto log = logging::get("coordinator");
  if (max_views > 0) settings.max_views = max_views;
  settings.deterministic = common.deterministic;
  const std::string run_id = common.run_id.empty() ? "run" : common.run_id;  // the run's id, whoever started it
  const std::filesystem::path& out_dir = common.out;

  const scene::SceneSetup setup = node::load_setup(common);
  const kinematics::ArmModel arm = robot::make_arm(setup.robot, setup.file);
  dds::Participant participant = node::join_domain(common, kName);
  std::optional<Resume> resume;
  if (continue_run) resume = read_earlier_run(out_dir, run_id);
  DdsPipelineOptions options;
  options.run_id = run_id;
  // Past every id the coordinator before it can have used: microseconds since the epoch outrun
  // any coordinator's requests (fewer than one a microsecond).
  if (resume) options.first_request_id = dds::now_ns() / 1000;
  options.method = *parse_view_method(method);  // checked by --method's validator
  options.out_dir = out_dir;
  DdsPipeline pipeline(participant, options, &arm);
  // Its heartbeat says which run it leads; its final kStateStopping (on any exit) ends the run on
  // the hosts that do not run the coordinator (vantage_launch --host-plan).
  dds::StatusPublisher status(participant, std::string(dds::status_names::kCoordinator), run_id);
  status.set_state(msg::kStateReady, "waiting for the services");

  log->info("waiting for the services on domain {}", participant.domain_id());
  if (auto ok = pipeline.wait_for_services(Seconds(30.0)); !ok) {
    log->error("{}", ok.error().describe());
    return dds::stop_requested() ? node::kExitOk : node::kExitRunFailed;
  }
  if (resume) {
    status.set_state(msg::kStateReady, "started again: waiting for the arm to come to rest");
    auto rest = pipeline.joints_at_rest(Seconds(settings.motion_timeout_s));
    if (!rest) {
      log->error("cannot go on with the run: {}", rest.error().describe());
      return dds::stop_requested() ? node::kExitOk : node::kExitRunFailed;
    }
    resume->next_scan_sequence = next_scan_sequence(resume->done, pipeline.last_sequence_reported());
    log->info("going on with run {} from {}: {} iterations recorded, next scan {}", run_id, (out_dir / "run.json").string(),
              resume->done.iterations.size(), resume->next_scan_sequence);
    std::printf("coordinator: started again: going on after iteration %zu (its next scan is %llu)\n",
                resume->done.iterations.size(), static_cast<unsigned long long>(resume->next_scan_sequence));
  }
  log->info("ready");
  status.set_state(msg::kStateBusy, fmt::format("iteration {}: scanning", resume ? resume->done.iterations.size() + 1 : 1));

  ReportInput record;
  record.run_id = run_id;
  record.scene = setup.name;
  record.method = method;
  if (!sensor_name.empty()) record.sensor = sensor_name;
  record.deterministic = settings.deterministic;
  // After every iteration, so that a stop at any moment leaves what was done on disk.
  const auto save = [&](const RunRecord& run) {
    record.run = run;
    if (auto ok = write_text_atomically(out_dir / "run.json", report_json(record) + '\n'); !ok)
      log->error("the run record was not saved: {}", ok.error().describe());
  };

  RunRecord partial;
  if (resume) partial.iterations = resume->done.iterations;
  print_header();
  Coordinator machine(pipeline, settings, [&](const IterationRecord& r) {
    print_iteration(r);
    partial.iterations.push_back(r);
    save(partial);
    status.set_state(msg::kStateBusy, progress_line(r, settings.max_views));  // vantage_monitor shows it
  });
  const RunRecord run = machine.run(resume);
  save(run);
  status.set_state(msg::kStateBusy, fmt::format("ended after {} views: {}", run.iterations.size(), run.termination));
  if (auto saved = pipeline.save_model_cloud(out_dir / "model" / "views" / "final.ply"); !saved)
    log->warn("the final model cloud was not saved: {}", saved.error().describe());
  std::printf("coordinator: %s after %zu views (%d exploration), %d collisions, %d scans never fused, %.1f s\n",
              run.termination.c_str(), run.iterations.size(), run.exploration_views, run.collisions, run.scans_never_fused,
              run.total_s);
  return exit_code(run);
}

}  // namespace vantage::coordinator
