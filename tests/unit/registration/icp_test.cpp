// The aligner on two scans of the bunny: exact recovery without noise, and the figures the
// checks rely on.
#include <cstdio>
#include <numbers>

#include <gtest/gtest.h>

#include "bunny_fixture.hpp"

namespace vantage::registration {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

TEST(Icp, RecoversAKnownOffsetWithoutNoise) {
  testing::BunnyWorldSettings ws;
  ws.noise = false;
  testing::BunnyWorld world(ws);
  ModelSettings ms;
  ms.roi = world.roi();
  ObjectModel model(ms);
  const auto poses = testing::ring_views(world.center(), 2, 0.45, 30 * kDeg, 0.0, 36 * kDeg);
  const ScanInput first = world.scan_input({poses[0], poses[0]}, 1);
  std::vector<Eigen::Vector3f> w;
  for (const auto& p : first.points_sensor) {
    const Eigen::Vector3d q = poses[0] * p.cast<double>();
    if (ms.roi.contains(q)) w.push_back(q.cast<float>());
  }
  model.fuse(w, poses[0].translation());
  const ScanInput second = world.scan_input({poses[1], poses[1]}, 2);
  std::vector<Eigen::Vector3f> src;
  for (const auto& p : second.points_sensor)
    if (ms.roi.contains(poses[1] * p.cast<double>())) src.push_back(p);
  const geometry::Pose offset = geometry::from_xyz_rpy({0.004, -0.003, 0.002}, {0.3 * kDeg, 0.2 * kDeg, -0.3 * kDeg});
  for (const geometry::Pose& init : {poses[1], geometry::Pose(poses[1] * offset)}) {
    const IcpResult r = align_point_to_plane(model, src, init, IcpSettings{});
    const double dt = geometry::translation_distance(r.T_world_sensor, poses[1]);
    const double dr = geometry::rotation_angle(r.T_world_sensor, poses[1]) / kDeg;
    std::printf("model %zu pts, source %zu: it %d conv %d overlap %.3f rmse %.2f mm ratio %.3g err %.3f mm %.4f deg\n",
                model.size(), src.size(), r.iterations, r.converged, r.overlap, 1e3 * r.rmse_m, r.degeneracy_ratio,
                1e3 * dt, dr);
    // The bound is the bias of the quadratic surface fit on the bunny's curved parts, not noise.
    EXPECT_LT(dt, 0.001);
    EXPECT_LT(dr, 0.1);
  }
}

}  // namespace
}  // namespace vantage::registration
