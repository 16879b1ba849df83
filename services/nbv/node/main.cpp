// vantage_nbv: the NBV service. Reads only the scene's SceneSetup (sensor, workspace, ROI).
#include <CLI/CLI.hpp>

#include "nbv_node.hpp"
#include "vantage/logging/log.hpp"

int main(int argc, char** argv) {
  using namespace vantage;
  CLI::App app{"Vantage nbv: the paper's NBV search over the 5-D viewpoint space, and baselines"};
  std::string scene_arg, out_dir, run_id, config_file, method;
  int domain = -1;
  unsigned seed = 1;
  app.add_option("--scene", scene_arg, "scene file or name (only its SceneSetup is read)")->required();
  app.add_option("--out", out_dir, "run output folder (unused: nbv writes no files)");
  app.add_option("--domain", domain, "DDS domain id");
  app.add_option("--run-id", run_id, "run id for message headers");
  app.add_option("--seed", seed, "seed of the random baselines");
  app.add_option("--config", config_file, "nbv settings YAML (services/nbv/nbv.yaml format)");
  app.add_option("--method", method, "default method when a request does not say")
      ->check(CLI::IsMember({"target_cones", "random", "information_gain"}));
  bool deterministic = false;  // the request's budget is only a wait for versions: accepted like every service
  app.add_flag("--deterministic", deterministic, "accepted like every service: the NBV's work is fixed already");
  CLI11_PARSE(app, argc, argv);
  auto log = logging::get("nbv");
  try {
    dds::install_signal_handlers();
    const scene::SceneSetup setup = scene::load_scene_setup(scene::resolve_scene_path(scene_arg));
    nbv_node::NodeSettings settings = config_file.empty() ? nbv_node::NodeSettings{} : nbv_node::load_settings(config_file);
    settings.run_id = run_id;
    settings.planner.baseline.seed = seed;
    if (!method.empty()) settings.planner.method = *nbv::method_from_string(method);
    dds::Participant participant(dds::ParticipantOptions{}.with_name("nbv").with_domain(domain));
    nbv_node::NbvNode node(participant, setup, settings);
    node.run();
    return 0;
  } catch (const ConfigError& e) {
    log->error("configuration: {}", e.what());
    return 2;
  } catch (const std::exception& e) {
    log->error("{}", e.what());
    return 1;
  }
}
