// MapChecker's brick-mask sphere test agrees with OccupancyMap::spheres (free iff free, and an
// occupied answer only when the map sees an occupied voxel), and summarize() + refresh() keep
// it in step with deltas. Its hierarchical motion check (inflated spheres over blocks of samples)
// answers exactly as testing every sample with the map's own query, its touched bricks cover
// every brick any sample's spheres overlap, and motion_touches equals the per-sample test.
// config_status gives the map's exact three-state answer (occupied over unknown).
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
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
  int free_count = 0, nonfree = 0, mixed = 0;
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
      // config_status is the map's exact answer: occupied whenever any voxel touched is.
      const Status exact = checker.config_status(q);
      ASSERT_EQ(static_cast<int>(exact), static_cast<int>(expect)) << "round " << round << " k " << k;
      mixed += got == Status::kUnknown && exact == Status::kOccupied;
      ++(got == Status::kFree ? free_count : nonfree);
    }
  }
  EXPECT_GT(free_count, 50);
  EXPECT_GT(nonfree, 50);
  EXPECT_GT(mixed, 0);  // configurations check_config calls unknown that collide: the case config_status is for
}

// Random boxes of free / occupied / unknown over a free map, as one delta.
void random_boxes(map::OccupancyMap& m, MapChecker& checker, std::mt19937& rng, int boxes, bool all_free_first) {
  const auto& spec = m.spec();
  map::MapDelta d;
  d.base_version = m.version();
  d.new_version = m.version() + 1;
  std::vector<std::uint8_t> next(m.states().begin(), m.states().end());
  if (all_free_first) std::fill(next.begin(), next.end(), static_cast<std::uint8_t>(map::Occupancy::kFree));
  for (int b = 0; b < boxes; ++b) {
    std::uniform_int_distribution<int> px(0, spec.dims.x() - 10), pz(0, spec.dims.z() - 10), sz(1, 10), st(0, 9);
    const int x0 = px(rng), y0 = px(rng), z0 = pz(rng), s = sz(rng);
    const int v = st(rng);
    const auto state = v < 2 ? map::Occupancy::kFree : v < 7 ? map::Occupancy::kUnknown : map::Occupancy::kOccupied;
    for (int z = z0; z < std::min(spec.dims.z(), z0 + s); ++z)
      for (int y = y0; y < std::min(spec.dims.y(), y0 + s); ++y)
        for (int x = x0; x < std::min(spec.dims.x(), x0 + s); ++x) next[spec.index({x, y, z})] = static_cast<std::uint8_t>(state);
  }
  for (std::uint32_t i = 0; i < next.size(); ++i)
    if (next[i] != m.states()[i]) d.changes.emplace_back(i, static_cast<map::Occupancy>(next[i]));
  const BrickChange change = checker.summarize(d);
  ASSERT_TRUE(m.apply(d).has_value());
  checker.refresh(change);
}

TEST(MapChecker, MotionCheckEqualsEverySampleCheckedAndWatchesCoverTheSweep) {
  const auto arm = kinematics::ArmModel::builtin("kuka_kr5_sixx_r650", geometry::Pose::Identity());
  const kinematics::RobotCollisionModel robot(arm);
  map::GridSpec spec;
  spec.origin_m = {-1.0, -1.0, -0.2};
  spec.dims = {200, 200, 150};
  map::OccupancyMap m(spec);
  MapChecker checker(m, robot);
  std::mt19937 rng(11);
  const auto& lim = arm.limits();
  const Eigen::Vector3i bricks = (spec.dims.array() + 7) / 8;
  int free_motions = 0, unknown_motions = 0, occupied_motions = 0, touches = 0, misses = 0, edges_between_free = 0,
      blocked_between = 0;
  for (int round = 0; round < 4; ++round) {
    random_boxes(m, checker, rng, round == 0 ? 30 : 15, round == 0);
    for (int k = 0; k < 60; ++k) {
      Joints a, b;
      for (int j = 0; j < 6; ++j) {
        a[j] = std::uniform_real_distribution<double>(lim.lower_rad[j], lim.upper_rad[j])(rng);
        b[j] = std::clamp(a[j] + std::uniform_real_distribution<double>(-0.6, 0.6)(rng), lim.lower_rad[j], lim.upper_rad[j]);
      }
      const int n = checker.motion_samples(a, b) - 1;
      // Reference: every sample with the map's own query, and the bricks each sphere overlaps.
      bool all_free = true, any_occupied = false;
      std::vector<BrickId> need, interior_need;
      std::vector<kinematics::Sphere> ks;
      for (int i = 0; i <= n; ++i) {
        const Joints q = i == 0 ? a : i == n ? b : Joints(a + (b - a) * (static_cast<double>(i) / n));
        robot.spheres(q, ks);
        std::vector<map::Sphere> ms;
        for (const auto& s : ks) {
          ms.push_back({s.center_m, s.radius_m});
          const Eigen::Vector3d r = Eigen::Vector3d::Constant(s.radius_m);
          const Eigen::Vector3i lo = spec.key_at(s.center_m - r).cwiseMax(0) / 8;
          const Eigen::Vector3i hi = spec.key_at(s.center_m + r).cwiseMin(spec.dims - Eigen::Vector3i::Ones()) / 8;
          for (int z = lo.z(); z <= hi.z(); ++z)
            for (int y = lo.y(); y <= hi.y(); ++y)
              for (int x = lo.x(); x <= hi.x(); ++x) {
                need.push_back(static_cast<BrickId>(x + bricks.x() * (y + bricks.y() * z)));
                if (i > 0 && i < n) interior_need.push_back(need.back());
              }
        }
        const map::VolumeStatus st = m.spheres(ms);
        all_free = all_free && st == map::VolumeStatus::kFree;
        any_occupied = any_occupied || st == map::VolumeStatus::kOccupied;
      }
      std::vector<BrickId> touched;
      const CheckResult r = checker.check_motion(a, b, &touched);
      ASSERT_EQ(r.status == Status::kFree, all_free) << "round " << round << " k " << k;
      if (r.status == Status::kOccupied) {
        ASSERT_TRUE(any_occupied);
        ++occupied_motions;
      } else if (r.status == Status::kUnknown) {
        ASSERT_LE(touched.size(), 1u);  // only the blocker's brick: the item waits for it
        ++unknown_motions;
      } else {
        ++free_motions;
        std::sort(touched.begin(), touched.end());
        std::sort(need.begin(), need.end());
        need.erase(std::unique(need.begin(), need.end()), need.end());
        ASSERT_TRUE(std::includes(touched.begin(), touched.end(), need.begin(), need.end()))
            << "a free motion must watch every brick its spheres overlap";
      }
      // As a roadmap edge between free ends: same answer, with or without the stop hint.
      if (checker.check_config(a, nullptr).status == Status::kFree && checker.check_config(b, nullptr).status == Status::kFree) {
        int hint = -1;
        std::vector<BrickId> edge_touched;
        const CheckResult e1 = checker.check_edge(a, b, &edge_touched, &hint);
        ASSERT_EQ(e1.status == Status::kFree, all_free);
        ASSERT_EQ(hint >= 0, !all_free);
        const CheckResult e2 = checker.check_edge(a, b, nullptr, &hint);
        ASSERT_EQ(e2.status == Status::kFree, all_free);
        if (all_free) {  // the interior's bricks at least (the ends' nodes watch theirs)
          std::sort(edge_touched.begin(), edge_touched.end());
          edge_touched.erase(std::unique(edge_touched.begin(), edge_touched.end()), edge_touched.end());
          for (BrickId x : interior_need) ASSERT_TRUE(std::binary_search(edge_touched.begin(), edge_touched.end(), x));
        }
        ++edges_between_free;
        // Unknown voxels at the middle of a free edge: it waits, from any hint; freed again: free.
        if (all_free && blocked_between < 20) {
          // The voxel at the middle position of the sphere that travels farthest.
          std::vector<kinematics::Sphere> ka, kb;
          robot.spheres(a, ka);
          robot.spheres(b, kb);
          std::size_t far = 0;
          for (std::size_t i = 1; i < ka.size(); ++i)
            if ((ka[i].center_m - kb[i].center_m).norm() > (ka[far].center_m - kb[far].center_m).norm()) far = i;
          robot.spheres(a + 0.5 * (b - a), ks);
          const Eigen::Vector3i key = spec.key_at(ks[far].center_m);
          auto set_cube = [&](map::Occupancy state) {
            map::MapDelta d;
            d.base_version = m.version();
            d.new_version = m.version() + 1;
            if (spec.contains(key)) d.changes.emplace_back(spec.index(key), state);
            const BrickChange change = checker.summarize(d);
            ASSERT_TRUE(m.apply(d).has_value());
            checker.refresh(change);
          };
          set_cube(map::Occupancy::kUnknown);
          if (checker.check_config(a, nullptr).status == Status::kFree && checker.check_config(b, nullptr).status == Status::kFree) {
            int h = -1;
            ASSERT_EQ(checker.check_edge(a, b, nullptr, &h).status, Status::kUnknown);
            ASSERT_GT(h, 0);
            ASSERT_EQ(checker.check_edge(a, b, nullptr, &h).status, Status::kUnknown);
            set_cube(map::Occupancy::kFree);
            ASSERT_EQ(checker.check_edge(a, b, nullptr, &h).status, Status::kFree);
            ASSERT_EQ(h, -1);
            ++blocked_between;
          } else {
            set_cube(map::Occupancy::kFree);
          }
        }
      }
      // motion_touches against a few voxels near the motion's middle equals the per-sample test.
      robot.spheres(a + 0.5 * (b - a), ks);
      std::vector<Eigen::Vector3f> voxels;
      for (int v = 0; v < 4; ++v) {
        const auto& s = ks[std::uniform_int_distribution<std::size_t>(0, ks.size() - 1)(rng)];
        const Eigen::Vector3d p = s.center_m + Eigen::Vector3d::Random() * (s.radius_m + 0.2);
        voxels.push_back(spec.center(spec.key_at(p)).cast<float>());
      }
      bool expect_touch = false;
      for (int i = 0; i <= n && !expect_touch; ++i)
        expect_touch = checker.config_touches(i == 0 ? a : i == n ? b : Joints(a + (b - a) * (static_cast<double>(i) / n)), voxels);
      ASSERT_EQ(checker.motion_touches(a, b, voxels), expect_touch) << "round " << round << " k " << k;
      ++(expect_touch ? touches : misses);
    }
  }
  std::printf("motions: %d free, %d unknown, %d occupied, %d between free ends; voxel sets %d touched, %d missed\n",
              free_motions, unknown_motions, occupied_motions, edges_between_free, touches, misses);
  EXPECT_GT(free_motions, 20);
  EXPECT_GE(edges_between_free, free_motions);
  EXPECT_GT(blocked_between, 10);
  EXPECT_GT(unknown_motions, 10);
  EXPECT_GT(occupied_motions, 5);
  EXPECT_GT(touches, 10);
  EXPECT_GT(misses, 10);
}

}  // namespace
}  // namespace vantage::motion
