// Benchmark: one 256x256 scan of a ~50k-triangle mesh on one core, against the 20 ms
// budget, with packet (16-wide) and single-ray traversal side by side.
//   sensor_sim_bench [--repeats N]
#include <algorithm>
#include <chrono>
#include <ctime>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "vantage/scene/primitives.hpp"
#include "vantage/scene/mesh_io.hpp"
#include "vantage/robot/robot.hpp"
#include "vantage/scene/scene.hpp"
#include "vantage/sensor_sim/scanner.hpp"
#include "vantage/sensor_sim/simulated_sensor.hpp"

using namespace vantage;
using Clock = std::chrono::steady_clock;

namespace {

double ms_since(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

// CPU time of this thread: on a shared, loaded machine wall time mostly measures the neighbours.
double thread_cpu_ms() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec * 1e3 + ts.tv_nsec * 1e-6;
}

// A wavy height field: 2 * cells^2 triangles, 1.2 m across, amplitude 5 cm.
geometry::TriangleMesh wavy_sheet(int cells) {
  auto m = scene::make_grid(1.2, cells);
  for (auto& v : m.vertices) v.z() = 0.05f * std::sin(12.0f * v.x()) * std::cos(9.0f * v.y());
  return m;
}

struct Row {
  std::string name;
  std::size_t triangles;
  double build_ms;
  double packet_ms;
  double single_ms;
  int valid;
};

Row run(const std::string& name, const geometry::TriangleMesh& mesh_world, int repeats, double distance_m) {
  sensor_sim::NoiseSettings noise;
  sensor_sim::Scanner scanner(sensor_model::SensorSpec{}, noise);
  auto t0 = Clock::now();
  if (!scanner.caster().add_static(mesh_world)) std::abort();
  const double build_ms = ms_since(t0);
  // Sensor `distance_m` from the mesh centre, looking at it obliquely.
  const Eigen::Vector3d centre = mesh_world.bounds().center().cast<double>();
  const Eigen::Vector3d eye = centre + distance_m * Eigen::Vector3d(0.25, -0.3, 0.8).normalized();
  const geometry::Pose T = geometry::look_along(eye, centre - eye, 0.0);
  std::vector<double> packet, single;
  sensor_sim::ScanStats stats;
  for (int r = 0; r < repeats + 1; ++r) {
    sensor_sim::ReportedState rep;
    rep.sequence = static_cast<std::uint64_t>(r);
    double c0 = thread_cpu_ms();
    auto image = scanner.scan(T, rep, {}, &stats);
    const double ms = thread_cpu_ms() - c0;
    if (!image) std::abort();
    if (r > 0) packet.push_back(ms);  // first scan warms caches
    // Reference: the same rays one by one (rtcIntersect1).
    const auto& rays = scanner.rays();
    const Eigen::Vector3f o = T.translation().cast<float>();
    const Eigen::Matrix3f R = T.linear().cast<float>();
    c0 = thread_cpu_ms();
    int hits = 0;
    for (int i : rays.cone_pixels()) {
      hits += scanner.caster().cast(o, R * rays.dir(i), 0.0f, 3.0f).mesh >= 0;
    }
    const double ms1 = thread_cpu_ms() - c0;
    if (hits < 0) std::abort();
    if (r > 0) single.push_back(ms1);
  }
  std::sort(packet.begin(), packet.end());
  std::sort(single.begin(), single.end());
  return {name, mesh_world.size(), build_ms, packet[packet.size() / 2], single[single.size() / 2], stats.valid};
}

}  // namespace

int main(int argc, char** argv) {
  int repeats = 20;
  for (int i = 1; i + 1 < argc; ++i) {
    if (std::strcmp(argv[i], "--repeats") == 0) repeats = std::max(1, std::atoi(argv[i + 1]));
  }
  std::vector<Row> rows;
  rows.push_back(run("wavy sheet 158x158 @0.9m", wavy_sheet(158), repeats, 0.9));
  // The Stanford bunny (3,674 triangles) subdivided twice: 58,784 triangles, scaled to 0.25 m.
  const auto bunny_path = std::string(VANTAGE_SOURCE_DIR) + "/config/scenes/meshes/bunny.ply";
  if (auto bunny = scene::load_mesh(bunny_path)) {
    auto m = scene::subdivide(*bunny, 2);
    const auto b = m.bounds();
    const float s = 0.25f / b.sizes().maxCoeff();
    for (auto& v : m.vertices) v = (v - b.center()) * s;
    rows.push_back(run("bunny x16 @0.35m", m, repeats, 0.35));
    rows.push_back(run("bunny x16 @0.9m", m, repeats, 0.9));
  } else {
    std::printf("bunny not loaded: %s\n", bunny.error().message.c_str());
  }
  // The default scenes as the node scans them: static bodies plus the arm's links posed by FK.
  for (const char* name : {"bunny", "chair"}) {
    const auto sc = scene::load_scene(std::string(VANTAGE_SOURCE_DIR) + "/config/scenes/" + name + ".yaml");
    sensor_sim::NoiseSettings noise;
    const auto t0 = Clock::now();
    sensor_sim::SimulatedSensor sim(sc, robot::make_arm(sc.setup.robot, sc.setup.file), noise);
    const double build_ms = ms_since(t0);
    const auto q = robot::initial_joints(sc.setup.robot);
    std::vector<double> ms;
    sensor_sim::ScanStats stats;
    for (int r = 0; r < repeats + 1; ++r) {
      const double c1 = thread_cpu_ms();
      if (!sim.scan(q, q, static_cast<std::uint64_t>(r), 0.0, &stats)) std::abort();
      if (r > 0) ms.push_back(thread_cpu_ms() - c1);
    }
    std::sort(ms.begin(), ms.end());
    rows.push_back({std::string(name) + " scene + arm links", sim.scanner().caster().triangle_count(), build_ms,
                    ms[ms.size() / 2], 0.0, stats.valid});
  }
  std::printf("\n256x256 scan (pi/4 cone, %d rays), one core, median thread CPU time of %d scans (build: wall)\n",
              static_cast<int>(sensor_model::RayTable(sensor_model::SensorSpec{}).cone_pixels().size()), repeats);
  std::printf("%-28s %10s %10s %12s %12s %10s %12s %8s\n", "mesh", "triangles", "build ms", "packet16 ms",
              "single ms", "single/pk", "budget 20ms", "valid");
  for (const auto& r : rows) {
    if (r.single_ms > 0) {
      std::printf("%-28s %10zu %10.2f %12.2f %12.2f %10.2f %11.2fx %8d\n", r.name.c_str(), r.triangles, r.build_ms,
                  r.packet_ms, r.single_ms, r.single_ms / r.packet_ms, 20.0 / r.packet_ms, r.valid);
    } else {
      std::printf("%-28s %10zu %10.2f %12.2f %12s %10s %11.2fx %8d\n", r.name.c_str(), r.triangles, r.build_ms,
                  r.packet_ms, "-", "-", 20.0 / r.packet_ms, r.valid);
    }
  }
  return 0;
}
