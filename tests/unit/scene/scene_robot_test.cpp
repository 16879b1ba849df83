// The default scenes are usable by the pipeline: the arm builds, its initial configuration is
// within limits, free of self collision and clear of every body, its first scan sees the object
// (and not itself); typical views around the ROI are IK-reachable; the chair's under-seat views
// are reachable free of collision out to the seat centre; and the simulated sensor stamps the
// reported state while casting from the true one.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <optional>
#include <numbers>

#include "vantage/evaluator/evaluator.hpp"
#include "vantage/evaluator/reachability.hpp"
#include "vantage/kinematics/collision_model.hpp"
#include "vantage/robot/robot.hpp"
#include "vantage/scene/scene.hpp"
#include "vantage/sensor_sim/simulated_sensor.hpp"

namespace vantage {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
const std::filesystem::path kScenes = std::filesystem::path(VANTAGE_SOURCE_DIR) / "config/scenes";

sensor_sim::NoiseSettings off() {
  sensor_sim::NoiseSettings n;
  n.enabled = false;
  return n;
}

bool reachable(const kinematics::ArmModel& arm, const Eigen::Vector3d& p, const Eigen::Vector3d& target,
               kinematics::Joints* q = nullptr) {
  for (double roll = -std::numbers::pi; roll < std::numbers::pi; roll += 15 * kDeg) {
    const auto sols = arm.inverse(geometry::look_along(p, target - p, roll));
    if (!sols.empty()) {
      if (q) *q = sols[0].q;
      return true;
    }
  }
  return false;
}

// A configuration that puts the sensor at T (any of 12 rolls) within limits, free of self collision
// and with every padded link sphere clear of the world (what evaluator::make_arm_reachability accepts).
std::optional<kinematics::Joints> free_configuration(const kinematics::ArmModel& arm,
                                                     const kinematics::RobotCollisionModel& collision,
                                                     const evaluator::SurfaceDistance& world, const geometry::Pose& T) {
  std::vector<kinematics::Sphere> spheres;
  for (int k = 0; k < 12; ++k) {
    const auto Tk = T * geometry::Pose(Eigen::AngleAxisd(2.0 * std::numbers::pi * k / 12, Eigen::Vector3d::UnitZ()));
    for (const auto& sol : arm.inverse(Tk)) {
      if (collision.self_collision(sol.q)) continue;
      collision.spheres(sol.q, spheres);
      if (std::all_of(spheres.begin(), spheres.end(),
                      [&](const auto& s) { return world.distance(s.center_m.template cast<float>()) > s.radius_m; })) {
        return sol.q;
      }
    }
  }
  return std::nullopt;
}

class DefaultScene : public ::testing::TestWithParam<const char*> {};

TEST_P(DefaultScene, InitialConfigurationIsValidAndSeesTheObject) {
  const auto scene = scene::load_scene(kScenes / (std::string(GetParam()) + ".yaml"));
  const auto arm = robot::make_arm(scene.setup.robot, scene.setup.file);
  const kinematics::Joints q0 = robot::initial_joints(scene.setup.robot);
  EXPECT_TRUE(arm.within_limits(q0));
  kinematics::RobotCollisionModel collision(arm);
  EXPECT_FALSE(collision.self_collision(q0));
  // The padded sphere cover of every moving link stays clear of every body.
  const evaluator::SurfaceDistance world(scene.world.merged());
  std::vector<kinematics::Sphere> spheres;
  collision.spheres(q0, spheres);
  ASSERT_FALSE(spheres.empty());
  for (const auto& s : spheres) {
    EXPECT_GT(world.distance(s.center_m.cast<float>()), s.radius_m) << "sphere at " << s.center_m.transpose();
  }
  // The base stands on the floor without touching it (a ground-truth collision check must not see contact).
  const auto base = arm.shape(0).mesh.transformed(arm.T_world_base());
  if (!base.empty()) {
    const double floor_top = scene.world.obstacles[0].mesh_world.bounds().max().z();
    EXPECT_EQ(scene.world.obstacles[0].name, "floor");
    EXPECT_GT(base.bounds().min().z(), floor_top) << GetParam();
  }
  // The workspace holds the arm at its initial configuration.
  std::vector<geometry::Pose> frames;
  arm.link_poses(q0, frames);
  for (const auto& T : frames) EXPECT_TRUE(scene.setup.workspace.contains(T.translation())) << T.translation().transpose();
  // ... and the object and every obstacle (the floor, a support, spans it).
  const auto inside = [&](const geometry::TriangleMesh& m) {
    const auto b = m.bounds();
    return scene.setup.workspace.contains(b.min().cast<double>()) && scene.setup.workspace.contains(b.max().cast<double>());
  };
  EXPECT_TRUE(inside(scene.world.object.mesh_world));
  for (const auto& b : scene.world.obstacles) {
    if (b.kind == scene::BodyKind::kObstacle) {
      EXPECT_TRUE(inside(b.mesh_world)) << b.name;
    }
  }

  sensor_sim::SimulatedSensor sim(scene, arm, off());
  sensor_sim::ScanStats stats;
  auto image = sim.scan(q0, q0, 1, 0.0, &stats);
  ASSERT_TRUE(image) << image.error().message;
  EXPECT_GT(stats.mesh_hits[sensor_sim::SimulatedSensor::kObjectMesh], 5000) << GetParam();
  EXPECT_EQ(stats.robot_hits, 0);
  EXPECT_EQ(stats.too_close, 0);
}

TEST_P(DefaultScene, TypicalViewsAreReachable) {
  const auto scene = scene::load_scene_setup(kScenes / (std::string(GetParam()) + ".yaml"));
  const auto arm = robot::make_arm(scene.robot, scene.file);
  const Eigen::Vector3d c = scene.roi.center_m;
  // Scanning distances that suit each arm: the KR5 reaches ~0.65 m, the large arm ~1.6 m (the chair
  // stands 1.45 m out so that the arm reaches under its seat; a larger sphere leaves its back out of reach).
  const bool bunny = std::string(GetParam()) == "bunny";
  const double standoff = bunny ? 0.30 : 0.60;
  int total = 0, ok = 0;
  for (double el = 15; el <= 75; el += 15) {
    for (double az = 0; az < 360; az += 30) {
      const Eigen::Vector3d d(std::cos(el * kDeg) * std::cos(az * kDeg), std::cos(el * kDeg) * std::sin(az * kDeg),
                              std::sin(el * kDeg));
      ++total;
      ok += reachable(arm, c + standoff * d, c);
    }
  }
  std::printf("%s: %d of %d views on a %.2f m sphere about the ROI are IK-reachable\n", GetParam(), ok, total, standoff);
  EXPECT_GE(ok, total * 3 / 4);
  // Straight above, and for the bunny the far side (behind it, seen from the robot); the chair's
  // back is beyond the large arm's reach: its far-side views are traded for those under the seat.
  if (bunny) {
    EXPECT_TRUE(reachable(arm, c + standoff * Eigen::Vector3d(0.7071, 0, 0.7071), c));
  }
  EXPECT_TRUE(reachable(arm, c + Eigen::Vector3d(0, 0, standoff), c));
}

// Each scene's obstacles matter: they block arm poses that reach views, and they hide surface that
// the arm could otherwise scan.
TEST_P(DefaultScene, ObstaclesBlockPosesAndOccludeSurface) {
  const std::string name = GetParam();
  const auto scene = scene::load_scene(kScenes / (name + ".yaml"));
  const double standoff = name == "bunny" ? 0.30 : 0.76;
  const auto arm = robot::make_arm(scene.setup.robot, scene.setup.file);
  scene::SceneWorld bare = scene.world;
  std::erase_if(bare.obstacles, [](const scene::Body& b) { return b.kind == scene::BodyKind::kObstacle; });
  ASSERT_LT(bare.obstacles.size(), scene.world.obstacles.size());
  const auto with = evaluator::make_arm_reachability(arm, scene.world);
  const auto without = evaluator::make_arm_reachability(arm, bare);
  const Eigen::Vector3d c = scene.setup.roi.center_m;
  int free_with = 0, free_without = 0;
  for (double el = 0; el <= 75; el += 15) {
    for (double az = 0; az < 360; az += 20) {
      const Eigen::Vector3d p = c + standoff * Eigen::Vector3d(std::cos(el * kDeg) * std::cos(az * kDeg),
                                                          std::cos(el * kDeg) * std::sin(az * kDeg), std::sin(el * kDeg));
      const auto T = geometry::look_along(p, c - p, 0.0);
      const bool a = with(T), b = without(T);
      EXPECT_LE(a, b);  // obstacles only ever take poses away
      free_with += a;
      free_without += b;
    }
  }
  std::printf("%s: %d of 108 views collision-free with the obstacles, %d without\n", name.c_str(), free_with, free_without);
  EXPECT_LT(free_with, free_without - 5);
  // Scannable surface from arm-reachable poses, with and without the obstacles.
  const auto gt = evaluator::sample_surface(scene.world.object.mesh_world, 3000, 1);
  evaluator::ScannableSettings settings;
  settings.directions_per_sphere = 120;
  const auto m_with = evaluator::scannable_mask(gt, scene.world, scene.setup, settings, with).value();
  const auto m_without = evaluator::scannable_mask(gt, bare, scene.setup, settings, without).value();
  const double f_with = std::count(m_with.mask.begin(), m_with.mask.end(), 1) / 3000.0;
  const double f_without = std::count(m_without.mask.begin(), m_without.mask.end(), 1) / 3000.0;
  std::printf("%s: scannable from reachable poses %.1f %% with the obstacles, %.1f %% without\n", name.c_str(), 100 * f_with,
              100 * f_without);
  for (std::size_t i = 0; i < gt.points.size(); ++i) EXPECT_LE(m_with.mask[i], m_without.mask[i]);
  // The bunny's post and wall stand close; the chair's cabinet, column and crate mostly block motion.
  EXPECT_LT(f_with, f_without - (name == "bunny" ? 0.02 : 0.01));
}

INSTANTIATE_TEST_SUITE_P(Scenes, DefaultScene, ::testing::Values("bunny", "chair"));

// The paper's point (Figure 4): the arm reaches under the chair's seat and scans its underside.
// Views from 0.15-0.25 m below the underside, looking straight up, over a grid from near the seat's
// front edge to its centre; each counts if some IK solution is within limits, free of self collision
// and clear of every body (evaluator::make_arm_reachability, padded link spheres).
TEST(ChairScene, UnderSeatViewsReachableAndSeeTheUnderside) {
  const auto scene = scene::load_scene(kScenes / "chair.yaml");
  const auto arm = robot::make_arm(scene.setup.robot, scene.setup.file);
  const auto reach = evaluator::make_arm_reachability(arm, scene.world);
  // The seat is the chair's widest part: the bounds give its front edge (towards the robot) and centre.
  const auto b = scene.world.object.mesh_world.bounds();
  const double front_x = b.min().x(), center_x = 0.5 * (b.min().x() + b.max().x()), center_y = 0.5 * (b.min().y() + b.max().y());
  ASSERT_NEAR(center_x - front_x, 0.22, 1e-4);
  constexpr double kUnderside = 0.41;  // seat top 0.45 m, 4 cm thick (chair.yaml)
  int total = 0, ok = 0;
  for (const double inset : {0.05, 0.10, 0.15, 0.22}) {  // 0.22: the seat centre
    int ok_here = 0;
    for (const double dy : {-0.08, 0.0, 0.08}) {
      for (const double depth : {0.15, 0.20, 0.25}) {
        const Eigen::Vector3d eye(front_x + inset, center_y + dy, kUnderside - depth);
        ++total;
        ok_here += reach(geometry::look_along(eye, Eigen::Vector3d::UnitZ(), 0.0));
      }
    }
    std::printf("chair: %d of 9 upward views reachable and collision-free %.2f m inside the seat's front edge\n", ok_here, inset);
    EXPECT_GE(ok_here, 1) << inset;  // out to the seat centre
    ok += ok_here;
  }
  std::printf("chair: %d of %d upward views under the seat reachable and collision-free\n", ok, total);
  EXPECT_GE(ok, 24);
  // Tilted 20 degrees away from the robot, the centre opens further.
  int tilted = 0;
  const Eigen::Vector3d d(std::sin(20 * kDeg), 0, std::cos(20 * kDeg));
  for (const double dy : {-0.08, 0.0, 0.08}) {
    for (const double depth : {0.15, 0.20, 0.25}) {
      tilted += reach(geometry::look_along(Eigen::Vector3d(center_x, center_y + dy, kUnderside) - depth / d.z() * d, d, 0.0));
    }
  }
  std::printf("chair: %d of 9 views of the seat centre tilted 20 deg reachable and collision-free\n", tilted);
  EXPECT_GE(tilted, 2);

  // One of them, 0.15 m inside the front edge: the arm stays in the workspace and the scan sees the underside.
  kinematics::RobotCollisionModel collision(arm);
  const evaluator::SurfaceDistance world(scene.world.merged());
  const Eigen::Vector3d eye(front_x + 0.15, center_y, kUnderside - 0.20);
  const auto q = free_configuration(arm, collision, world, geometry::look_along(eye, Eigen::Vector3d::UnitZ(), 0.0));
  ASSERT_TRUE(q);
  std::vector<geometry::Pose> frames;
  arm.link_poses(*q, frames);
  for (const auto& T : frames) EXPECT_TRUE(scene.setup.workspace.contains(T.translation())) << T.translation().transpose();
  sensor_sim::SimulatedSensor sim(scene, arm, off());
  auto image = sim.scan(*q, *q, 1, 0.0);
  ASSERT_TRUE(image);
  const sensor_model::RayTable rays(sim.spec());
  int underside = 0;
  for (const auto& p : sensor_model::to_points(*image, rays)) {
    underside += std::abs(p.point.z() - static_cast<float>(kUnderside)) < 0.003f &&
                 std::abs(p.point.x() - static_cast<float>(center_x)) < 0.2f && std::abs(p.point.y() - static_cast<float>(center_y)) < 0.2f;
  }
  EXPECT_GT(underside, 2000);
}

TEST(SimulatedSensor, StampsReportedStateAndSeesItself) {
  const auto scene = scene::load_scene(kScenes / "bunny.yaml");
  const auto arm = robot::make_arm(scene.setup.robot, scene.setup.file);
  sensor_sim::SimulatedSensor sim(scene, arm, off());
  const kinematics::Joints q0 = robot::initial_joints(scene.setup.robot);
  kinematics::Joints q_rep = q0;
  q_rep[1] += 0.01;  // the encoders are off by 10 mrad
  auto truth = sim.scan(q0, q0, 3, 1.5);
  auto reported = sim.scan(q0, q_rep, 4, 2.5);
  ASSERT_TRUE(truth && reported);
  EXPECT_EQ(truth->ranges_m.size(), reported->ranges_m.size());
  for (std::size_t i = 0; i < truth->ranges_m.size(); ++i) {
    const float a = truth->ranges_m[i], b = reported->ranges_m[i];
    ASSERT_TRUE((std::isnan(a) && std::isnan(b)) || a == b) << i;  // cast from the same true pose
  }
  EXPECT_TRUE(reported->T_world_sensor.isApprox(arm.forward(q_rep), 1e-12));
  EXPECT_FALSE(reported->T_world_sensor.isApprox(arm.forward(q0), 1e-6));
  EXPECT_EQ(reported->joints_rad, q_rep);
  EXPECT_EQ(reported->sequence, 4u);
  EXPECT_EQ(reported->stamp_s, 2.5);
  EXPECT_TRUE(reported->validate());
  // Looking down at its own base from above: the scan sees the robot.
  kinematics::Joints q_self;
  ASSERT_TRUE(reachable(arm, Eigen::Vector3d(0.25, -0.25, 0.55), Eigen::Vector3d(0.0, 0.0, 0.15), &q_self));
  sensor_sim::ScanStats stats;
  ASSERT_TRUE(sim.scan(q_self, q_self, 5, 0.0, &stats));
  EXPECT_GT(stats.robot_hits, 500);
  const kinematics::Joints nan_q = kinematics::Joints::Constant(std::numeric_limits<double>::quiet_NaN());
  EXPECT_FALSE(sim.scan(nan_q, q0, 6, 0.0));
}

TEST(RobotFlags, JointsInDegreesFromTheCommandLine) {
  const kinematics::Joints q = robot::parse_joints_deg("30,-20,40,0,60.5,-180", "--joints-deg");
  const double deg = std::numbers::pi / 180.0;
  EXPECT_NEAR(q[0], 30 * deg, 1e-12);
  EXPECT_NEAR(q[1], -20 * deg, 1e-12);
  EXPECT_NEAR(q[4], 60.5 * deg, 1e-12);
  EXPECT_NEAR(q[5], -180 * deg, 1e-12);
  const auto message = [](const std::string& text) {
    try {
      robot::parse_joints_deg(text, "--initial-deg");
    } catch (const ConfigError& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_EQ(message("1,2,3,4,5"), "--initial-deg: expected 6 comma-separated angles, got 5");
  EXPECT_EQ(message("1,2,x,4,5,6"), "--initial-deg: 'x' is not a number");
  EXPECT_EQ(message("1,2,3deg,4,5,6"), "--initial-deg: '3deg' is not a number");
  EXPECT_EQ(message("1,2,nan,4,5,6"), "--initial-deg: 'nan' is not a number");
}

}  // namespace
}  // namespace vantage
