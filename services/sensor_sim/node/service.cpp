#include "service.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <ctime>

#include "vantage/logging/log.hpp"
#include "vantage/robot/robot.hpp"
#include "vantage/scene/scene.hpp"
#include "vantage/sensor_sim/scan_io.hpp"
#include "vantage/sensor_sim/simulated_sensor.hpp"

namespace vantage::sensor_sim::node {

vantage::node::CommonHelp Service::help() {
  return {.out = "run output folder (unused: the sensor writes no files in DDS mode)",
          .seed = "noise seed (default: the scene's)",
          .deterministic = "scan from joint states received after the request (docs/deterministic.md)"};
}

void Service::add_flags(CLI::App& app) {
  app.add_flag("--no-noise", no_noise, "exact ranges");
  app.add_flag("--true-from-reported", settings.true_from_reported, "cast from the reported joints (no arm_sim truth topic)");
  app.add_option("--joints-deg", joints_deg, "file mode: true joint angles in degrees, comma separated");
  app.add_option("--reported-joints-deg", reported_deg, "file mode: reported joints (default: the true ones)");
  app.add_option("--write-scan", write_prefix, "file mode: output prefix");
  app.add_option("--repeat", repeat, "file mode: scans to time")->check(CLI::Range(1, 100000));
}

namespace {

double thread_cpu_ms() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec * 1e3 + ts.tv_nsec * 1e-6;
}

// One scan (timed `repeat` times) written to `prefix`.{json,ranges.f32,ply}, its figures printed.
int file_mode(SimulatedSensor& sim, const kinematics::Joints& q_true, const kinematics::Joints& q_reported,
              const std::string& prefix, int repeat) {
  std::vector<double> ms, cpu_ms;
  ScanStats stats;
  Expected<sensor_model::RangeImage> image;
  for (int r = 0; r < std::max(1, repeat); ++r) {
    const auto t0 = std::chrono::steady_clock::now();
    const double c0 = thread_cpu_ms();
    image = sim.scan(q_true, q_reported, 1, 0.0, &stats);
    cpu_ms.push_back(thread_cpu_ms() - c0);
    ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
    if (!image) throw ConfigError(image.error().message);
  }
  if (auto ok = write_scan(prefix, *image); !ok) throw ConfigError(ok.error().message);
  std::sort(ms.begin(), ms.end());
  std::sort(cpu_ms.begin(), cpu_ms.end());
  const auto& t = image->T_world_sensor.translation();
  std::printf("scan -> %s.{json,ranges.f32,ply}\n", prefix.c_str());
  std::printf("sensor (reported) at [%.3f, %.3f, %.3f]\n", t.x(), t.y(), t.z());
  std::printf("pixels: %d in cone, %d valid (%d on the object, %d on the robot), %d no return, %d too close, %d grazing\n",
              stats.in_cone, stats.valid, stats.mesh_hits.empty() ? 0 : stats.mesh_hits[0], stats.robot_hits,
              stats.no_return, stats.too_close, stats.grazing);
  std::printf("scan time: median %.2f ms wall, %.2f ms thread CPU (min %.2f) over %zu scans (one core)\n",
              ms[ms.size() / 2], cpu_ms[cpu_ms.size() / 2], cpu_ms.front(), ms.size());
  return vantage::node::kExitOk;
}

}  // namespace

int Service::run(const vantage::node::CommonOptions& common) {
  auto log = logging::get("sensor");
  settings.states_after_request = common.deterministic;
  const scene::Scene scene = scene::load_scene(scene::resolve_scene_path(common.scene));
  NoiseSettings noise = noise_from(scene.setup.sensor.noise);
  if (common.seed) noise.seed = *common.seed;
  if (no_noise) noise.enabled = false;
  SimulatedSensor sim(scene, robot::make_arm(scene.setup.robot, scene.setup.file), noise);

  if (!write_prefix.empty() || !joints_deg.empty()) {
    if (write_prefix.empty()) throw ConfigError("--joints-deg needs --write-scan <prefix>");
    const kinematics::Joints q_true =
        joints_deg.empty() ? robot::initial_joints(scene.setup.robot) : robot::parse_joints_deg(joints_deg, "--joints-deg");
    const kinematics::Joints q_rep = reported_deg.empty() ? q_true : robot::parse_joints_deg(reported_deg, "--reported-joints-deg");
    return file_mode(sim, q_true, q_rep, write_prefix, repeat);
  }

  dds::Participant participant = vantage::node::join_domain(common, "sensor");
  settings.run_id = common.run_id;
  SensorSimNode service(participant, sim, settings);
  log->info("scene {}: {} triangles, {}x{} rays; domain {}", scene.setup.name, sim.scanner().caster().triangle_count(),
            sim.spec().width, sim.spec().height, participant.domain_id());
  log->info("ready");
  service.run();
  log->info("stopping after {} scans", service.scans_published());
  return vantage::node::kExitOk;
}

}  // namespace vantage::sensor_sim::node
