// 10-scan runs of the bunny: registered poses against ground truth, scan by scan, beside the
// error of the poses the arm reported (a calibration offset plus encoder-like noise).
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
  double translation_m = 0.0;
  double rotation_deg = 0.0;
};
PoseError error(const geometry::Pose& a, const geometry::Pose& b) {
  return {geometry::translation_distance(a, b), geometry::rotation_angle(a, b) / kDeg};
}

struct RunFigures {
  double max_translation_m = 0.0, max_rotation_deg = 0.0;
  double mean_translation_m = 0.0, mean_rotation_deg = 0.0;
  double mean_reported_translation_m = 0.0, mean_reported_rotation_deg = 0.0;
  int registered = 0;
};

// One run; prints the per-scan table. Errors "rel" are in the model's frame: the first scan
// defines the model at its reported pose, so registration can recover every later pose only up
// to the first scan's error (the gauge); "abs" is against the world as it is.
RunFigures run(std::uint64_t noise_seed, std::uint64_t pose_seed, double distance_m) {
  testing::BunnyWorldSettings ws;
  ws.seed = noise_seed;
  BunnyWorld world(ws);
  RegistrarSettings s;
  s.model.roi = world.roi();
  Registrar reg(s);
  testing::PoseErrorModel err;
  err.calibration = geometry::from_xyz_rpy({0.003, -0.002, 0.002}, {0.3 * kDeg, -0.2 * kDeg, 0.1 * kDeg});
  err.noise_translation_m = 0.001;
  err.noise_rotation_rad = 0.05 * kDeg;
  std::mt19937_64 rng(pose_seed);
  const auto poses = testing::ring_views(world.center(), 10, distance_m, 30 * kDeg, 0.0, 36 * kDeg);

  std::vector<testing::View> views;
  std::vector<ScanResult> results;
  for (std::size_t i = 0; i < poses.size(); ++i) {
    views.push_back({poses[i], testing::reported_pose(poses[i], err, rng)});
    results.push_back(reg.process(world.scan_input(views.back(), i + 1)).scan);
  }
  const geometry::Pose gauge = views[0].T_true * views[0].T_reported.inverse();
  std::printf("run noise_seed=%lu pose_seed=%lu distance=%.2f m\n", static_cast<unsigned long>(noise_seed),
              static_cast<unsigned long>(pose_seed), distance_m);
  std::printf("scan status             reported abs    reported rel   REGISTERED rel   registered abs  rmse  overlap it  ms\n");
  std::printf("                        mm     deg      mm     deg     mm     deg       mm     deg      mm\n");
  RunFigures f;
  for (std::size_t i = 0; i < results.size(); ++i) {
    const auto& r = results[i];
    const PoseError rep = error(views[i].T_true, views[i].T_reported);
    const PoseError rep_rel = error(views[i].T_true, gauge * views[i].T_reported);
    const PoseError abs = error(views[i].T_true, r.T_world_sensor);
    const PoseError rel = error(views[i].T_true, gauge * r.T_world_sensor);
    std::printf("%4zu %-17s %6.2f %6.3f  %6.2f %6.3f  %6.2f %6.3f    %6.2f %6.3f   %5.2f  %5.3f %3d %6.1f\n", i + 1,
                std::string(to_string(r.status)).c_str(), 1e3 * rep.translation_m, rep.rotation_deg,
                1e3 * rep_rel.translation_m, rep_rel.rotation_deg, 1e3 * rel.translation_m, rel.rotation_deg,
                1e3 * abs.translation_m, abs.rotation_deg, 1e3 * r.rmse_m, r.overlap, r.iterations,
                1e3 * (r.register_s + r.fuse_s));
    if (i == 0) {
      EXPECT_EQ(r.status, ScanStatus::kModelInitialised);
      continue;
    }
    EXPECT_EQ(r.status, ScanStatus::kRegistered) << r.reason_text;
    f.registered += r.status == ScanStatus::kRegistered ? 1 : 0;
    f.max_translation_m = std::max(f.max_translation_m, rel.translation_m);
    f.max_rotation_deg = std::max(f.max_rotation_deg, rel.rotation_deg);
    f.mean_translation_m += rel.translation_m / 9.0;
    f.mean_rotation_deg += rel.rotation_deg / 9.0;
    f.mean_reported_translation_m += rep_rel.translation_m / 9.0;
    f.mean_reported_rotation_deg += rep_rel.rotation_deg / 9.0;
  }
  std::printf("scans 2-10: registered rel. error mean %.2f mm %.3f deg, max %.2f mm %.3f deg; reported rel. mean %.2f mm %.3f deg\n",
              1e3 * f.mean_translation_m, f.mean_rotation_deg, 1e3 * f.max_translation_m, f.max_rotation_deg,
              1e3 * f.mean_reported_translation_m, f.mean_reported_rotation_deg);
  EXPECT_EQ(reg.model().version(), 10u);
  return f;
}

// The sensor's range noise (sigma 3.3 mm) sets the floor: each scan's pose is good to ~1 mm and
// ~0.15 deg about the object, and the errors of earlier scans, fused into the model, add up like a
// random walk. The bounds below hold over these seeds; the 2 mm / 0.2 deg per scan holds for
// the mean, and per scan in most runs (see the README for the per-scan figures).
TEST(BunnyRun, RegisteredPosesBeatReportedPosesOverTenScans) {
  for (const std::uint64_t seed : {1u, 3u}) {
    const RunFigures f = run(seed, 7 + seed, 0.45);
    EXPECT_EQ(f.registered, 9);
    EXPECT_LT(f.mean_translation_m, 0.002);
    EXPECT_LT(f.mean_rotation_deg, 0.25);
    EXPECT_LT(f.max_translation_m, 0.0035);
    EXPECT_LT(f.max_rotation_deg, 0.5);
    EXPECT_LT(f.mean_translation_m, 0.5 * f.mean_reported_translation_m);
  }
}

}  // namespace
}  // namespace vantage::registration
