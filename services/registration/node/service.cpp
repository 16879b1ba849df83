#include "service.hpp"

#include "convert.hpp"
#include "registration_node.hpp"
#include "vantage/kinematics/collision_model.hpp"
#include "vantage/logging/log.hpp"
#include "vantage/robot/robot.hpp"

namespace vantage::registration::node {

vantage::node::CommonHelp Service::help() {
  return {.out = "run output folder: the model goes to <out>/model/",
          .deterministic = "accepted like every service: registration's work is fixed already"};
}

void Service::add_flags(CLI::App& app) {
  app.add_option("--on-failure", policy, "what a scan that fails registration becomes")
      ->check(CLI::IsMember({"hold_back", "fuse_at_reported", "discard"}))
      ->capture_default_str();
  app.add_option("--voxel", voxel_m, "model voxel edge in metres")->check(CLI::PositiveNumber)->capture_default_str();
}

namespace {

FailurePolicy failure_policy(const std::string& name) {
  if (name == "fuse_at_reported") return FailurePolicy::kFuseAtReported;
  if (name == "discard") return FailurePolicy::kDiscard;
  return FailurePolicy::kHoldBack;  // the flag's check admits only the three names
}

// The robot's sphere cover with its base, padded as the mapping's self-filter pads it by
// default: the scanner sees the arm's own links when a view looks past them.
decltype(NodeSettings::robot_spheres) robot_spheres(const scene::SceneSetup& setup) {
  kinematics::SphereModelSettings with_base;
  with_base.include_base = true;
  const auto model = std::make_shared<kinematics::RobotCollisionModel>(robot::make_arm(setup.robot, setup.file), with_base);
  return [model](const kinematics::Joints& q, std::vector<kinematics::Sphere>& out) {
    model->spheres(q, out);
    for (auto& s : out) s.radius_m += kinematics::kSelfFilterPaddingM;
  };
}

}  // namespace

int Service::run(const vantage::node::CommonOptions& common) {
  auto log = logging::get("registration");
  // Planners' knowledge only: the setup (ROI, sensor), never the scene's bodies.
  const scene::SceneSetup setup = vantage::node::load_setup(common);
  RegistrarSettings settings;
  settings.model.roi = roi_box(setup.roi);
  settings.model.voxel_m = voxel_m;
  settings.on_failure = failure_policy(policy);
  if (auto ok = settings.validate(); !ok) throw ConfigError(setup.file.string() + ": registration settings: " + ok.error().message);
  NodeSettings node_settings;
  node_settings.run_id = common.run_id;
  node_settings.robot_spheres = robot_spheres(setup);
  if (!common.out.empty()) node_settings.out_dir = common.out;

  install_request_signal();
  dds::Participant participant = vantage::node::join_domain(common, kName);
  RegistrationNode n(participant, settings, node_settings);
  const auto& roi = settings.model.roi;
  log->info("scene {}: ROI [{:.3f} {:.3f} {:.3f}]..[{:.3f} {:.3f} {:.3f}], voxel {} m, domain {}, model v{}; ready", setup.name,
            roi.min_m.x(), roi.min_m.y(), roi.min_m.z(), roi.max_m.x(), roi.max_m.y(), roi.max_m.z(), voxel_m,
            participant.domain_id(), n.registrar().model().version());
  n.run();
  log->info("stopping: model v{}, {} points", n.registrar().model().version(), n.registrar().model().size());
  return vantage::node::kExitOk;
}

}  // namespace vantage::registration::node
