#include "service.hpp"

#include "nbv_node.hpp"

namespace vantage::nbv_node {

node::CommonHelp Service::help() {
  return {.scene = "scene file or name (only its SceneSetup is read)",
          .out = "run output folder: nbv.journal, the scans its targets came from (restored by an nbv started again)",
          .seed = "seed of the random baselines",
          .deterministic = "accepted like every service: the NBV's work is fixed already"};
}

void Service::add_flags(CLI::App& app) {
  app.add_option("--config", config_file, "nbv settings YAML (services/nbv/nbv.yaml format)");
  app.add_option("--method", method, "default method when a request does not say")
      ->check(CLI::Validator(view_method_problem, "METHOD"));
}

int Service::run(const node::CommonOptions& common) {
  const scene::SceneSetup setup = node::load_setup(common);
  NodeSettings settings = config_file.empty() ? NodeSettings{} : load_settings(config_file);
  settings.run_id = common.run_id;
  if (!common.out.empty()) settings.journal_file = common.out / "nbv.journal";
  settings.planner.baseline.seed = common.seed.value_or(1);
  if (!method.empty()) settings.planner.method = *parse_view_method(method);  // checked by --method's validator
  dds::Participant participant = node::join_domain(common, kName);
  NbvNode service(participant, setup, settings);
  service.run();
  return node::kExitOk;
}

}  // namespace vantage::nbv_node
