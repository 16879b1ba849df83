#include "service.hpp"

#include <fmt/format.h>

#include <chrono>
#include <limits>

#include "mapping_node.hpp"
#include "vantage/config/yaml.hpp"
#include "vantage/kinematics/collision_model.hpp"
#include "vantage/logging/log.hpp"
#include "vantage/robot/robot.hpp"

namespace vantage::mapping::node {

vantage::node::CommonHelp Service::help() {
  return {.out = "run output folder: the final map goes to <out>/map.bt",
          .deterministic = "with use_registered_pose, wait for registration without a timeout (docs/deterministic.md)"};
}

void Service::add_flags(CLI::App& app) {
  app.add_option("--config", config_file, "YAML file with a 'mapping:' section (docs: services/mapping/README.md)");
  app.add_option("--map", map_file, "final map file (.bt or .ot), overrides --out and the config");
  app.add_option("--initial-version", initial_version,
                 "the empty map's version (default: the start time in s << 20); a replay gives the recorded run's, "
                 "so that its versions and deltas are the recorded ones");
}

namespace {

MappingSettings load_settings(const std::string& config_file, const scene::SceneSetup& setup, bool deterministic) {
  MappingSettings settings;
  if (!config_file.empty()) {
    const auto root = config::Node::load_file(config_file);
    if (root.has("mapping")) settings = MappingSettings::from_yaml(root["mapping"]);
  }
  settings.integrator.max_range_m = std::min(settings.integrator.max_range_m, setup.sensor.spec.max_range_m);
  // A scan integrated at its measured pose because registration was slow would make the map
  // depend on the machine's load.
  if (deterministic) settings.registered_pose_timeout_s = std::numeric_limits<double>::infinity();
  return settings;
}

// The base is rendered in every scan that looks at it; mapped as an obstacle it touched link 1's
// padded spheres in every configuration (one such scan dropped 6,000 roadmap nodes).
std::vector<map::Sphere> base_spheres(const kinematics::RobotCollisionModel& robot_model) {
  kinematics::SphereModelSettings with_base;
  with_base.include_base = true;
  const kinematics::RobotCollisionModel whole(robot_model.arm(), with_base);
  std::vector<kinematics::Sphere> at;
  whole.spheres(kinematics::Joints::Zero(), at);
  std::vector<map::Sphere> base;
  for (std::size_t i = 0; i < at.size(); ++i)
    if (whole.link_spheres()[i].frame == 0) base.push_back({at[i].center_m, at[i].radius_m});
  return base;
}

}  // namespace

int Service::run(const vantage::node::CommonOptions& common) {
  auto log = logging::get("mapping");
  // Planners' knowledge only: the setup (robot, sensor, workspace), never the scene's bodies.
  const scene::SceneSetup setup = vantage::node::load_setup(common);
  const MappingSettings settings = load_settings(config_file, setup, common.deterministic);
  map::GridSpec grid;
  grid.origin_m = setup.workspace.origin_m;
  grid.voxel_m = setup.workspace.voxel_m;
  grid.dims = setup.workspace.dims();

  // The robot's padded sphere cover for the self-filter and the start seed.
  const kinematics::RobotCollisionModel robot_model(robot::make_arm(setup.robot, setup.file));
  auto robot_spheres = [&robot_model, buffer = std::vector<kinematics::Sphere>()](const kinematics::Joints& q,
                                                                               std::vector<map::Sphere>& out) mutable {
    robot_model.spheres(q, buffer);
    for (const auto& s : buffer) out.push_back(map::Sphere{s.center_m, s.radius_m});
  };
  MappingCore core(grid, settings, robot_spheres);
  auto base = base_spheres(robot_model);
  log->info("self filter: {} spheres of the robot's base", base.size());
  core.set_fixed_robot_spheres(std::move(base));

  NodeSettings node_settings;
  node_settings.run_id = common.run_id;
  if (!map_file.empty()) node_settings.final_map = map_file;
  else if (!settings.final_map.empty()) node_settings.final_map = settings.final_map;
  else if (!common.out.empty()) node_settings.final_map = common.out / "map.bt";

  // A journal in the output folder is this run's map from a mapping process that died: go on from it.
  const std::filesystem::path journal_file = common.out.empty() ? std::filesystem::path() : common.out / "map.journal";
  std::optional<JournalContents> restored;
  if (!journal_file.empty() && std::filesystem::exists(journal_file)) {
    auto contents = ScanJournal::read(journal_file);
    if (!contents) throw ConfigError(contents.error().message + " (remove it to start the map afresh)");
    restored = std::move(*contents);
  }
  // Versions start from the start time (<< 20), so a restarted mapping process continues above
  // every version it published before and replicas resync from its first snapshot; a restored one
  // has the journal's versions.
  const auto epoch_s = std::chrono::duration_cast<std::chrono::seconds>(std::chrono::system_clock::now().time_since_epoch()).count();
  const std::uint64_t version_0 =
      restored ? restored->initial_version : initial_version.value_or(static_cast<std::uint64_t>(epoch_s) << 20);
  core.set_initial_version(version_0);

  install_request_signal();
  dds::Participant participant = vantage::node::join_domain(common, kName);
  MappingNode service(participant, core, node_settings);
  const kinematics::Joints q_initial = robot::initial_joints(setup.robot);
  const auto start_free = start_seed(robot_model, q_initial, settings, grid.voxel_m);
  if (restored) {
    // The same seed and scans as the process that wrote the journal, then one snapshot of it all.
    if (settings.seed_start_free) {
      if (auto seeded = core.seed_free(q_initial, start_free.extra, start_free.above); !seeded)
        throw ConfigError("seeding the restored map: " + seeded.error().describe());
    }
    if (auto replayed = core.replay(*restored); !replayed) throw ConfigError(journal_file.string() + ": " + replayed.error().message);
    log->info("map restored from {}: {} scans{}, version {}", journal_file.string(), restored->scans.size(),
              restored->torn_bytes ? fmt::format(" ({} bytes of a torn last record dropped)", restored->torn_bytes) : "",
              core.version());
    service.publish_snapshot();
  } else {
    service.publish_snapshot();  // version of the empty map: replicas start from it
    if (settings.seed_start_free) service.seed(q_initial, start_free.extra, start_free.above);
  }
  if (!journal_file.empty()) {
    auto journal = restored ? ScanJournal::append_to(journal_file, *restored) : ScanJournal::create(journal_file, version_0);
    if (!journal) throw ConfigError(journal.error().message);
    service.set_journal(std::move(*journal));
  }
  log->info("scene {}: grid {}x{}x{} at {} m, domain {}, versions from {}; ready", setup.name, grid.dims.x(), grid.dims.y(),
            grid.dims.z(), grid.voxel_m, participant.domain_id(), core.version());
  service.run();
  log->info("stopping after {} scans (map version {})", service.scans_integrated(), core.version());
  return vantage::node::kExitOk;
}

}  // namespace vantage::mapping::node
