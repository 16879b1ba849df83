#include "service.hpp"

#include <numbers>

#include "vantage/logging/log.hpp"
#include "vantage/robot/robot.hpp"

namespace vantage::scip::node {

vantage::node::CommonHelp Service::help() {
  return {.scene = "scene file or name: the robot, and the image's cone and ranges (its sensor section)",
          .out = "run output folder (unused: the sensor writes no files)",
          .seed = "unused: a device has no seed",
          .deterministic = "accepted like every service (a device runs in real time)"};
}

void Service::add_flags(CLI::App& app) {
  app.add_option("--sensor-address", address, "tcp://HOST:PORT (UST, UTM) or serial:///dev/ttyACM0 (URG)")->required();
  app.add_option("--lines", settings.sweep.lines, "lines per sweep across the cone")->check(CLI::Range(16, 4096))->capture_default_str();
  app.add_option("--max-missing", settings.sweep.max_missing_fraction, "fraction of lines a sweep may lose")
      ->check(CLI::Range(0.0, 0.5))
      ->capture_default_str();
  app.add_option("--attempts", settings.attempts, "sweeps tried per scan request")->check(CLI::Range(1, 10))->capture_default_str();
  app.add_option("--reply-timeout", reply_timeout_s, "seconds a command's reply may take")
      ->check(CLI::Range(0.05, 30.0))
      ->capture_default_str();
}

int Service::run(const vantage::node::CommonOptions& common) {
  auto log = logging::get("sensor");
  auto device = parse_address(address);
  if (!device) throw ConfigError("--sensor-address: " + device.error().message);
  // The robot and the sensor's section only: a driver knows nothing of the scene's bodies.
  const scene::SceneSetup setup = vantage::node::load_setup(common);
  const auto arm = robot::make_arm(setup.robot, setup.file);
  DriverOptions options;
  options.reply_timeout = std::chrono::milliseconds(static_cast<long>(reply_timeout_s * 1e3));
  Driver driver(*device, options);
  dds::Participant participant = vantage::node::join_domain(common, "sensor");
  settings.run_id = common.run_id;
  const auto& spec = setup.sensor.spec;
  log->info("scene {}: image cone {:.1f} deg, ranges {}-{} m; device at {}; {} lines per sweep; domain {}", setup.name,
            spec.fov_rad * 180.0 / std::numbers::pi, spec.min_range_m, spec.max_range_m, device->text, settings.sweep.lines,
            participant.domain_id());
  ScipNode service(participant, driver, arm, spec, settings);
  service.run();
  log->info("stopping after {} scans", service.scans_published());
  return vantage::node::kExitOk;
}

}  // namespace vantage::scip::node
