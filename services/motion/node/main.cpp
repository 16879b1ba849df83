// vantage_motion: SBIC-PRM motion planning over DDS (see motion_node.hpp).
#include <CLI/CLI.hpp>

#include "motion_node.hpp"
#include "vantage/logging/log.hpp"

using namespace vantage;

int main(int argc, char** argv) {
  CLI::App app{"Vantage motion planner: SBIC-PRM in the partly known workspace, IK goals, exploration"};
  std::string scene_arg, out_dir, run_id = "run";
  int domain = -1;
  unsigned seed = 1;
  motion_node::NodeSettings settings;
  app.add_option("--scene", scene_arg, "scene file or name (only its SceneSetup is read)")->required();
  app.add_option("--out", out_dir, "run output folder (unused: motion writes no files)");
  app.add_option("--domain", domain, "DDS domain id");
  app.add_option("--run-id", run_id, "run id for message headers");
  app.add_option("--seed", seed, "roadmap sampling seed");
  app.add_option("--samples", settings.roadmap.sample_count, "roadmap samples")->capture_default_str();
  app.add_flag("--deterministic", settings.deterministic,
               "budgets buy a fixed amount of work instead of time: one seed, one run (docs/deterministic.md)");
  // The coordinator's iteration budget is 1 s: a scan that opens much space (up to 4000 edge
  // checks, 1.1 s on the chair) leaves the rest for while the arm moves.
  settings.roadmap.update_budget_s = 0.2;
  app.add_option("--roadmap-update-budget", settings.roadmap.update_budget_s,
                 "time a roadmap update may spend on edges that are not free, s (0: no limit)")
      ->check(CLI::Range(0.0, 60.0))
      ->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  settings.run_id = run_id;
  settings.roadmap.seed = seed;
  settings.planner.seed = seed;
  auto log = logging::get("motion");
  // Before any OMPL object exists: RRTConnect, shortcutting and the nearest-neighbour pivots then
  // draw the same numbers in every run.
  if (settings.deterministic) motion::seed_ompl(seed);
  try {
    dds::install_signal_handlers();
    const scene::SceneSetup setup = scene::load_scene_setup(scene::resolve_scene_path(scene_arg));
    dds::Participant participant(dds::ParticipantOptions().with_name("motion").with_domain(domain));
    motion_node::MotionNode node(participant, setup, settings);
    node.run();
    return 0;
  } catch (const ConfigError& e) {
    log->error("{}", e.what());
    return 2;
  } catch (const std::exception& e) {
    log->error("unexpected: {}", e.what());
    return 1;
  }
}
