#pragma once
// Test and benchmark harness: a default scene with the simulated scanner (ground truth, as the
// sensor simulator would see it), the mapping side (ProbabilisticMap + ScanIntegrator, seeded
// with the robot's start volume), and the motion side exactly as the node runs it (a replica fed
// by deltas, MapChecker, Roadmap, MotionPlanner). Only the scanner touches the ground truth.

#include <algorithm>
#include <cmath>
#include <memory>
#include <stdexcept>
#include <string>

#include "vantage/kinematics/collision_model.hpp"
#include "vantage/map/map_replica.hpp"
#include "vantage/map/probabilistic_map.hpp"
#include "vantage/map/scan_integrator.hpp"
#include "vantage/mapping/mapping_core.hpp"
#include "vantage/motion/map_checker.hpp"
#include "vantage/motion/planner.hpp"
#include "vantage/motion/roadmap.hpp"
#include "vantage/robot/robot.hpp"
#include "vantage/scene/scene.hpp"
#include "vantage/sensor_sim/scanner.hpp"

namespace vantage::motion::test {

inline map::GridSpec grid_of(const scene::Workspace& w) {
  map::GridSpec g;
  g.origin_m = w.origin_m;
  g.voxel_m = w.voxel_m;
  g.dims = w.dims();
  return g;
}

struct SimHarness {
  scene::Scene scene;
  kinematics::ArmModel arm;
  kinematics::RobotCollisionModel robot;
  sensor_sim::Scanner scanner;
  map::ProbabilisticMap primary;
  map::ScanIntegrator integrator;
  map::MapReplica replica;
  MapChecker checker;
  Roadmap roadmap;
  MotionPlanner planner;
  Joints q_initial;
  std::uint64_t sequence = 0;
  double last_update_s = 0.0;
  UpdateStats last_update;

  explicit SimHarness(const std::string& scene_name, RoadmapSettings rs = {}, PlannerSettings ps = {},
                      double start_margin_m = mapping::MappingSettings{}.seed_padding_m,
                      const WorkClock& clock = WorkClock::wall())
      : scene(scene::load_scene(scene::resolve_scene_path(scene_name))),
        arm(robot::make_arm(scene.setup.robot, scene.setup.file)),
        robot(arm),
        scanner(scene.setup.sensor.spec, sensor_sim::NoiseSettings{scene.setup.sensor.noise.enabled,
                                                                   scene.setup.sensor.noise.seed,
                                                                   scene.setup.sensor.noise.clip_sigma}),
        primary(grid_of(scene.setup.workspace)),
        replica(grid_of(scene.setup.workspace)),
        checker(replica.map(), robot),
        roadmap(checker, arm.limits().lower_rad, arm.limits().upper_rad, rs, clock),
        planner(arm, checker, roadmap, scene.setup.sensor.spec, ps),
        q_initial(robot::initial_joints(scene.setup.robot)) {
    for (const auto& body : {scene.world.object})
      if (!scanner.caster().add_static(body.mesh_world)) throw std::runtime_error("add_static");
    for (const auto& body : scene.world.obstacles)
      if (!scanner.caster().add_static(body.mesh_world)) throw std::runtime_error("add_static");
    roadmap.initialize();
    // What the mapping service seeds free at the start (mapping::start_seed): the robot's own
    // volume padded by start_margin_m, the arm's room to move and the base sweep.
    const mapping::MappingSettings ms;
    auto start_volume = spheres(q_initial);
    for (auto& s : start_volume) s.radius_m += start_margin_m;
    const auto seed = mapping::start_seed(robot, q_initial, ms, scene.setup.workspace.voxel_m);
    start_volume.insert(start_volume.end(), seed.extra.begin(), seed.extra.end());
    auto seeded = integrator.seed_free(primary, start_volume, seed.above);
    if (!seeded) throw std::runtime_error(seeded.error().describe());
    apply(seeded->delta);
  }

  std::vector<map::Sphere> spheres(const Joints& q) const {
    std::vector<kinematics::Sphere> ks;
    robot.spheres(q, ks);
    std::vector<map::Sphere> out;
    for (const auto& s : ks) out.push_back({s.center_m, s.radius_m});
    return out;
  }

  // What the motion node does per delta: summarise against the old replica, apply, update.
  void apply(const map::MapDelta& delta) {
    const BrickChange change = checker.summarize(delta);
    auto r = replica.on_delta(delta);
    if (!r) throw std::runtime_error(r.error().describe());
    checker.refresh(change);
    last_update = roadmap.update(change);
    last_update_s = last_update.seconds;
  }

  // The robot's own volume at q is free (it stands there): what mapping seeds at the start; the
  // tests also use it for configurations they place the robot at to build map knowledge.
  // Map knowledge "seeded by hand" for tests: the robot's volumes at configurations it could
  // stand at (spheres + margin) become free, except voxels within a voxel of the ground-truth
  // surfaces (so the seeded free space is truly free). One version step, like a scan.
  void seed_robot_volumes(const std::vector<Joints>& qs, double margin_m = 0.01) {
    const auto& spec = primary.spec();
    if (truth_occupied_.empty()) rasterize_truth();
    std::vector<std::uint32_t> misses;
    for (const auto& q : qs)
      for (const auto& s : spheres(q)) {
        const double r = s.radius_m + margin_m;
        const Eigen::Vector3i lo = spec.key_at(s.center_m - Eigen::Vector3d::Constant(r));
        const Eigen::Vector3i hi = spec.key_at(s.center_m + Eigen::Vector3d::Constant(r));
        for (int z = lo.z(); z <= hi.z(); ++z)
          for (int y = lo.y(); y <= hi.y(); ++y)
            for (int x = lo.x(); x <= hi.x(); ++x) {
              const Eigen::Vector3i key(x, y, z);
              if (!spec.contains(key) || (spec.center(key) - s.center_m).norm() > r) continue;
              const std::uint32_t i = spec.index(key);
              if (!truth_occupied_[i]) misses.push_back(i);
            }
      }
    std::sort(misses.begin(), misses.end());
    misses.erase(std::unique(misses.begin(), misses.end()), misses.end());
    apply(primary.update({}, misses));
  }

  // Ground-truth surface voxels, dilated by one voxel (test seeding only; planners never see it).
  void rasterize_truth() {
    const auto& spec = primary.spec();
    truth_occupied_.assign(spec.voxel_count(), 0);
    std::vector<const scene::Body*> bodies{&scene.world.object};
    for (const auto& b : scene.world.obstacles) bodies.push_back(&b);
    const double step = 0.4 * spec.voxel_m;
    for (const auto* b : bodies) {
      const auto& m = b->mesh_world;
      for (const auto& t : m.triangles) {
        const Eigen::Vector3d a = m.vertices[t[0]].cast<double>(), e1 = m.vertices[t[1]].cast<double>() - a,
                              e2 = m.vertices[t[2]].cast<double>() - a;
        const int n1 = std::max(1, static_cast<int>(std::ceil(e1.norm() / step)));
        const int n2 = std::max(1, static_cast<int>(std::ceil(e2.norm() / step)));
        for (int i = 0; i <= n1; ++i)
          for (int j = 0; j <= n2 - i * n2 / n1; ++j) {
            const Eigen::Vector3d p = a + e1 * (double(i) / n1) + e2 * (double(j) / n2);
            const Eigen::Vector3i k = spec.key_at(p);
            for (int dz = -1; dz <= 1; ++dz)
              for (int dy = -1; dy <= 1; ++dy)
                for (int dx = -1; dx <= 1; ++dx) {
                  const Eigen::Vector3i kk = k + Eigen::Vector3i(dx, dy, dz);
                  if (spec.contains(kk)) truth_occupied_[spec.index(kk)] = 1;
                }
          }
      }
    }
  }
  std::vector<std::uint8_t> truth_occupied_;

  // One simulated scan from configuration q, integrated and forwarded as a delta.
  map::ScanStats scan_at(const Joints& q) {
    const geometry::Pose T = arm.forward(q);
    sensor_sim::ReportedState reported;
    reported.sequence = ++sequence;
    reported.T_world_sensor = T;
    reported.joints_rad = q;
    auto image = scanner.scan(T, reported, {});
    if (!image) throw std::runtime_error(image.error().describe());
    auto res = integrator.integrate(primary, *image, spheres(q));
    if (!res) throw std::runtime_error(res.error().describe());
    apply(res->delta);
    return res->stats;
  }
};

}  // namespace vantage::motion::test
