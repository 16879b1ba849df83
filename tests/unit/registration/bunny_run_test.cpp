// A 10-scan run of the bunny: registered poses against ground truth, scan by scan, beside the
// error of the poses the arm reported.
#include <cstdio>
#include <cstdlib>
#include <numbers>

#include <gtest/gtest.h>

#include "bunny_fixture.hpp"

namespace vantage::registration {
namespace {

using testing::BunnyWorld;

constexpr double kDeg = std::numbers::pi / 180.0;

struct PoseError {
  double translation_m;
  double rotation_deg;
};
PoseError error(const geometry::Pose& a, const geometry::Pose& b) {
  return {geometry::translation_distance(a, b), geometry::rotation_angle(a, b) / kDeg};
}

RegistrarSettings settings_for(const BunnyWorld& world) {
  RegistrarSettings s;
  s.model.roi = world.roi();
  if (const char* r = std::getenv("REG_RADIUS")) s.model.normal_radius_m = std::atof(r);
  if (const char* r = std::getenv("REG_ROBUST")) s.icp.robust_scale_m = std::atof(r);
  if (const char* r = std::getenv("REG_VOXEL")) s.model.voxel_m = std::atof(r);
  if (const char* r = std::getenv("REG_BFRAC")) s.model.boundary_offset_fraction = std::atof(r);
  if (const char* r = std::getenv("REG_SRC_VOXEL")) s.source_voxel_m = std::atof(r);
  return s;
}

TEST(BunnyRun, RegisteredPosesWithinTwoMillimetresAndFifthOfADegree) {
  testing::BunnyWorldSettings ws;
  ws.noise = std::getenv("REG_NO_NOISE") == nullptr;
  if (const char* s = std::getenv("REG_SEED")) ws.seed = std::strtoull(s, nullptr, 10);
  BunnyWorld world(ws);
  Registrar reg(settings_for(world));
  testing::PoseErrorModel err;
  err.calibration = geometry::from_xyz_rpy({0.003, -0.002, 0.002}, {0.3 * kDeg, -0.2 * kDeg, 0.1 * kDeg});
  err.noise_translation_m = 0.001;
  err.noise_rotation_rad = 0.05 * kDeg;
  if (std::getenv("REG_NO_ERROR")) err = testing::PoseErrorModel{geometry::Pose::Identity(), 0.0, 0.0};
  std::mt19937_64 rng(7);
  const double distance = std::getenv("REG_DIST") ? std::atof(std::getenv("REG_DIST")) : 0.5;
  const auto poses = testing::ring_views(world.center(), 10, distance, 30 * kDeg, 0.0, 36 * kDeg);

  std::vector<testing::View> views;
  std::vector<ScanResult> results;
  for (std::size_t i = 0; i < poses.size(); ++i) {
    testing::View v{poses[i], testing::reported_pose(poses[i], err, rng)};
    views.push_back(v);
    const ProcessOutcome out = reg.process(world.scan_input(v, i + 1));
    results.push_back(out.scan);
  }
  // The first scan fixes the model frame: registration can recover poses only relative to it
  // (the gauge). `gauge` maps the model frame to the world as the first scan's error leaves it.
  const geometry::Pose gauge = views[0].T_true * views[0].T_reported.inverse();
  std::printf("scan status              reported(mm,deg)  registered(mm,deg)  rel.to.scan1(mm,deg)  rmse(mm) overlap  it  reg_ms fuse_ms model ratio\n");
  for (std::size_t i = 0; i < results.size(); ++i) {
    const auto& r = results[i];
    const PoseError rep = error(views[i].T_true, views[i].T_reported);
    const PoseError abs = error(views[i].T_true, r.T_world_sensor);
    const PoseError rel = error(views[i].T_true, gauge * r.T_world_sensor);
    std::printf("%4zu %-18s %6.2f %5.3f      %6.2f %5.3f       %6.2f %5.3f         %5.2f   %5.3f %3d %6.1f %6.1f %zu %.3f\n", i + 1,
                std::string(to_string(r.status)).c_str(), 1e3 * rep.translation_m, rep.rotation_deg,
                1e3 * abs.translation_m, abs.rotation_deg, 1e3 * rel.translation_m, rel.rotation_deg, 1e3 * r.rmse_m,
                r.overlap, r.iterations, 1e3 * r.register_s, 1e3 * r.fuse_s, reg.model().size(), r.degeneracy_ratio);
    if (i == 0) {
      EXPECT_EQ(r.status, ScanStatus::kModelInitialised);
      continue;
    }
    EXPECT_EQ(r.status, ScanStatus::kRegistered) << r.reason_text;
    EXPECT_LT(rel.translation_m, 0.002) << "scan " << i + 1;
    EXPECT_LT(rel.rotation_deg, 0.2) << "scan " << i + 1;
  }
  EXPECT_EQ(reg.model().version(), 10u);
}

}  // namespace
}  // namespace vantage::registration
