#include "service.hpp"

namespace vantage::motion_node {

node::CommonHelp Service::help() {
  return {.scene = "scene file or name (only its SceneSetup is read)",
          .out = "run output folder (unused: motion writes no files)",
          .seed = "roadmap sampling seed",
          .deterministic = "budgets buy a fixed amount of work instead of time: one seed, one run (docs/deterministic.md)"};
}

NodeSettings Service::defaults() {
  NodeSettings s;
  // The coordinator's iteration budget is 1 s: a scan that opens much space (up to 4000 edge
  // checks, 1.1 s on the chair) leaves the rest for while the arm moves.
  s.roadmap.update_budget_s = 0.2;
  return s;
}

void Service::add_flags(CLI::App& app) {
  app.add_option("--samples", settings.roadmap.sample_count, "roadmap samples")->capture_default_str();
  app.add_flag("--swept-sensor", settings.planner.swept_sensor,
               "the sensor is a swept line scanner (services/scip): views whose sweep is not known free are no goals");
  app.add_option("--roadmap-update-budget", settings.roadmap.update_budget_s,
                 "time a roadmap update may spend on edges that are not free, s (0: no limit)")
      ->check(CLI::Range(0.0, 60.0))
      ->capture_default_str();
}

int Service::run(const node::CommonOptions& common) {
  const auto seed = static_cast<std::uint32_t>(common.seed.value_or(1));
  settings.run_id = common.run_id.empty() ? "run" : common.run_id;  // the coordinator's default too
  settings.deterministic = common.deterministic;
  settings.roadmap.seed = seed;
  settings.planner.seed = seed;
  // Before any OMPL object exists: RRTConnect, shortcutting and the nearest-neighbour pivots then
  // draw the same numbers in every run.
  if (settings.deterministic) motion::seed_ompl(seed);
  const scene::SceneSetup setup = node::load_setup(common);
  dds::Participant participant = node::join_domain(common, kName);
  MotionNode service(participant, setup, settings);
  service.run();
  return node::kExitOk;
}

}  // namespace vantage::motion_node
