// MapChecker's brick-mask sphere test agrees with OccupancyMap::spheres (free iff free, and an
// occupied answer only when the map sees an occupied voxel), and summarize() + refresh() keep
// it in step with deltas.
#include <gtest/gtest.h>

#include <random>

#include "vantage/kinematics/collision_model.hpp"
#include "vantage/motion/map_checker.hpp"

namespace vantage::motion {
namespace {

TEST(MapChecker, AgreesWithTheMapOnRandomMapsAndConfigurations) {
  const auto arm = kinematics::ArmModel::builtin("kuka_kr5_sixx_r650", geometry::Pose::Identity());
  const kinematics::RobotCollisionModel robot(arm);
  map::GridSpec spec;
  spec.origin_m = {-1.0, -1.0, -0.2};
  spec.dims = {200, 200, 150};
  map::OccupancyMap m(spec);
  MapChecker checker(m, robot);
  std::mt19937 rng(3);
  const auto& lim = arm.limits();
  int free_count = 0, nonfree = 0;
  for (int round = 0; round < 6; ++round) {
    // Random boxes of free / occupied / unknown, as one delta.
    map::MapDelta d;
    d.base_version = m.version();
    d.new_version = m.version() + 1;
    std::vector<std::uint8_t> next(m.states().begin(), m.states().end());
    if (round == 0) std::fill(next.begin(), next.end(), static_cast<std::uint8_t>(map::Occupancy::kFree));
    for (int b = 0; b < (round == 0 ? 0 : 25); ++b) {
      std::uniform_int_distribution<int> px(0, 190), pz(0, 140), sz(1, 12), st(0, 9);
      const int x0 = px(rng), y0 = px(rng), z0 = pz(rng), s = sz(rng);
      const int v = st(rng);
      const auto state = v < 2 ? map::Occupancy::kFree : v < 7 ? map::Occupancy::kUnknown : map::Occupancy::kOccupied;
      for (int z = z0; z < std::min(150, z0 + s); ++z)
        for (int y = y0; y < std::min(200, y0 + s); ++y)
          for (int x = x0; x < std::min(200, x0 + s); ++x) next[spec.index({x, y, z})] = static_cast<std::uint8_t>(state);
    }
    for (std::uint32_t i = 0; i < next.size(); ++i)
      if (next[i] != m.states()[i]) d.changes.emplace_back(i, static_cast<map::Occupancy>(next[i]));
    const BrickChange change = checker.summarize(d);
    ASSERT_TRUE(m.apply(d).has_value());
    checker.refresh(change);
    for (int k = 0; k < 300; ++k) {
      Joints q;
      for (int j = 0; j < 6; ++j) q[j] = std::uniform_real_distribution<double>(lim.lower_rad[j], lim.upper_rad[j])(rng);
      std::vector<kinematics::Sphere> ks;
      robot.spheres(q, ks);
      std::vector<map::Sphere> ms;
      for (const auto& s : ks) ms.push_back({s.center_m, s.radius_m});
      const map::VolumeStatus expect = m.spheres(ms);
      const Status got = checker.check_config(q, nullptr).status;
      ASSERT_EQ(got == Status::kFree, expect == map::VolumeStatus::kFree) << "round " << round << " k " << k;
      if (got == Status::kOccupied) {
        ASSERT_EQ(expect, map::VolumeStatus::kOccupied);
      }
      ++(got == Status::kFree ? free_count : nonfree);
    }
  }
  EXPECT_GT(free_count, 50);
  EXPECT_GT(nonfree, 50);
}

}  // namespace
}  // namespace vantage::motion
