// The bunny scene as the system runs it: config/scenes/bunny.yaml, the KR5 arm, the sensor
// engineer's simulated sensor (object, pedestal, post, wall, the arm itself), and the world
// engineer's arm simulator for the encoders (calibration offset + noise). Views on the robot's
// side of the bunny, reached by IK; registered poses against the true FK, beside the reported.
#include <cstdio>
#include <numbers>

#include <gtest/gtest.h>

#include "vantage/arm_sim/arm_simulator.hpp"
#include "vantage/registration/registrar.hpp"
#include "vantage/robot/robot.hpp"
#include "vantage/scene/scene.hpp"
#include "vantage/sensor_sim/simulated_sensor.hpp"

namespace vantage::registration {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

TEST(SceneRun, BunnySceneWithArmEncoders) {
  const scene::Scene sc = scene::load_scene(scene::resolve_scene_path("bunny"));
  const kinematics::ArmModel arm = robot::make_arm(sc.setup.robot, sc.setup.file);
  sensor_sim::SimulatedSensor sim(sc, arm);
  RegistrarSettings s;
  const auto& roi = sc.setup.roi;
  const Eigen::Vector3d half = roi.half_extents_m ? *roi.half_extents_m : Eigen::Vector3d::Constant(roi.radius_m);
  s.model.roi = {roi.center_m - half, roi.center_m + half};
  Registrar reg(s);

  // Candidate views: 0.4 m from the ROI centre, 35 degrees up, on the robot's side (azimuth
  // around 180 degrees, the base is at the origin), 15 degrees apart; the first IK solution.
  std::vector<kinematics::Joints> qs;
  for (int k = 0; k < 24 && qs.size() < 10; ++k) {
    const double az = (180.0 + (k % 2 ? 1 : -1) * 15.0 * ((k + 1) / 2)) * kDeg;
    const double el = 35 * kDeg;
    const Eigen::Vector3d pos = roi.center_m + 0.4 * Eigen::Vector3d(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
    const auto ik = arm.inverse(geometry::look_along(pos, roi.center_m - pos));
    if (ik.empty()) continue;
    qs.push_back(ik.solutions[0].q);
  }
  ASSERT_GE(qs.size(), 6u) << "too few reachable views";
  // Sort by azimuth so consecutive views overlap (a sweep, as a planner with an overlap constraint goes).
  std::sort(qs.begin(), qs.end(), [&](const auto& a, const auto& b) {
    const Eigen::Vector3d pa = arm.forward(a).translation() - roi.center_m, pb = arm.forward(b).translation() - roi.center_m;
    return std::atan2(pa.y(), pa.x() < 0 ? -pa.x() : pa.x()) < std::atan2(pb.y(), pb.x() < 0 ? -pb.x() : pb.x());
  });

  geometry::Pose gauge = geometry::Pose::Identity();
  double max_t = 0, max_r = 0, mean_t = 0, mean_rep_t = 0;
  int registered = 0;
  std::printf("scan status             reported abs      reported rel      REGISTERED rel   rmse  overlap\n");
  for (std::size_t i = 0; i < qs.size(); ++i) {
    arm_sim::ArmSimSettings as;
    as.encoder.seed = 5;  // the same calibration offsets at every view
    arm_sim::ArmSimulator arm_sim(arm, {}, {}, as, qs[i]);
    const kinematics::Joints q_rep = arm_sim.reported_joints();
    auto image = sim.scan(qs[i], q_rep, i + 1, static_cast<double>(i));
    ASSERT_TRUE(image.has_value()) << image.error().describe();
    const geometry::Pose T_true = arm.forward(qs[i]);
    const ScanResult r = reg.process(scan_from_image(*image, sim.scanner().rays())).scan;
    if (i == 0) gauge = T_true * image->T_world_sensor.inverse();
    const double rt = geometry::translation_distance(T_true, gauge * image->T_world_sensor);
    const double rr = geometry::rotation_angle(T_true, gauge * image->T_world_sensor) / kDeg;
    const double et = geometry::translation_distance(T_true, gauge * r.T_world_sensor);
    const double er = geometry::rotation_angle(T_true, gauge * r.T_world_sensor) / kDeg;
    std::printf("%4zu %-17s %6.2f mm %5.3f deg  %6.2f mm %5.3f deg  %6.2f mm %5.3f deg  %5.2f %5.3f %s\n", i + 1,
                std::string(to_string(r.status)).c_str(), 1e3 * geometry::translation_distance(T_true, image->T_world_sensor),
                geometry::rotation_angle(T_true, image->T_world_sensor) / kDeg, 1e3 * rt, rr, 1e3 * et, er, 1e3 * r.rmse_m, r.overlap, r.reason_text.c_str());
    if (i == 0) continue;
    EXPECT_NE(r.status, ScanStatus::kFusedAtReported);
    if (r.status != ScanStatus::kRegistered) continue;  // refused scans are reported, not fused
    ++registered;
    max_t = std::max(max_t, et);
    max_r = std::max(max_r, er);
    mean_t += et;
    mean_rep_t += rt;
  }
  mean_t /= std::max(registered, 1);
  mean_rep_t /= std::max(registered, 1);
  std::printf("registered %d of %zu: mean %.2f mm (reported %.2f mm), max %.2f mm %.3f deg\n", registered, qs.size() - 1,
              1e3 * mean_t, 1e3 * mean_rep_t, 1e3 * max_t, max_r);
  EXPECT_GE(registered, static_cast<int>(qs.size()) - 3);
  EXPECT_LT(mean_t, 0.002);
  EXPECT_LT(max_t, 0.002);
  EXPECT_LT(max_r, 0.2);
}

}  // namespace
}  // namespace vantage::registration
