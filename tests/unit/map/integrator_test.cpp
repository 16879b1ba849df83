#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <iterator>
#include <random>

#include "synthetic_scan.hpp"
#include "vantage/map/probabilistic_map.hpp"
#include "vantage/map/scan_integrator.hpp"

using namespace vantage;
using namespace vantage::map;

namespace {

struct Fixture : ::testing::Test {
  sensor_model::SensorSpec spec;
  sensor_model::RayTable rays{spec};
  test::Scene scene = test::object_and_backdrop();
  GridSpec grid;
};

Eigen::Vector3d endpoint(const sensor_model::RangeImage& img, const sensor_model::RayTable& rays, int i) {
  return img.T_world_sensor * (rays.dir(i).cast<double>() * img.ranges_m[static_cast<std::size_t>(i)]);
}

}  // namespace

TEST_F(Fixture, ScanMarksEndpointsOccupiedFreeInFrontUnknownBehind) {
  const auto img = test::render(scene, rays, test::orbit_pose(0, 1), 0, 1, false);
  ProbabilisticMap map(grid);
  ScanIntegrator integ;
  auto r = integ.integrate(map, img);
  ASSERT_TRUE(r) << r.error().describe();
  const OccupancyMap& m = map.occupancy();
  // Every finite return inside the grid is an occupied voxel.
  std::size_t finite = 0;
  for (const int i : rays.cone_pixels()) {
    const float range = img.ranges_m[static_cast<std::size_t>(i)];
    if (!std::isfinite(range)) continue;
    const Eigen::Vector3d p = endpoint(img, rays, i);
    if (!grid.contains(grid.key_at(p))) continue;
    ++finite;
    ASSERT_EQ(m.at(p), Occupancy::kOccupied) << "pixel " << i;
  }
  EXPECT_GT(finite, 30000u);
  // Along the view axis: free halfway to the object, occupied on its surface, unknown behind it.
  const Eigen::Vector3d o = img.T_world_sensor.translation();
  const Eigen::Vector3d c(0.0, 0.0, 0.6);
  const Eigen::Vector3d dir = (c - o).normalized();
  EXPECT_EQ(m.at(o + dir * 0.4), Occupancy::kFree);
  EXPECT_EQ(m.at(c + dir * 0.2), Occupancy::kUnknown);
  // Free space beside the object, in front of the wall.
  EXPECT_EQ(m.at(Eigen::Vector3d(0.5, 0.9, 0.6)), Occupancy::kFree);
  // On a fresh map every observed voxel changed: the delta lists them all, ascending.
  const auto& ch = r->delta.changes;
  EXPECT_EQ(ch.size(), grid.voxel_count() - m.count(Occupancy::kUnknown));
  EXPECT_TRUE(std::is_sorted(ch.begin(), ch.end(), [](auto& a, auto& b) { return a.first < b.first; }));
  EXPECT_TRUE(std::adjacent_find(ch.begin(), ch.end(), [](auto& a, auto& b) { return a.first == b.first; }) == ch.end());
  EXPECT_EQ(r->delta.base_version, 0u);
  EXPECT_EQ(r->delta.new_version, 1u);
  EXPECT_EQ(map.version(), 1u);
}

TEST_F(Fixture, FreeSetIsSubsetOfExactTraversalAndHitsAreEqual) {
  IntegratorSettings settings;
  for (int k = 0; k < 3; ++k) {
    const auto img = test::render(scene, rays, test::orbit_pose(k, 3), static_cast<std::uint64_t>(k), 10u + static_cast<unsigned>(k));
    ProbabilisticMap ours(grid);
    ScanIntegrator integ(settings);
    ASSERT_TRUE(integ.integrate(ours, img));
    const ExactTouched ex = exact_touched(grid, img, rays, settings);
    std::size_t hits = 0;
    for (std::uint32_t i = 0; i < grid.voxel_count(); ++i) hits += ours.occupancy().at_index(i) == Occupancy::kOccupied;
    EXPECT_EQ(hits, ex.hits.size());
    for (const auto i : ex.hits) ASSERT_EQ(ours.occupancy().at_index(i), Occupancy::kOccupied);
    // Every free voxel of ours is a voxel the exact traversal crossed.
    std::vector<std::uint8_t> crossed(grid.voxel_count(), 0);
    for (const auto i : ex.misses) crossed[i] = 1;
    std::size_t free = 0;
    for (std::uint32_t i = 0; i < grid.voxel_count(); ++i)
      if (ours.occupancy().at_index(i) == Occupancy::kFree) {
        ASSERT_TRUE(crossed[i]) << "voxel " << i << " free but not crossed by any ray";
        ++free;
      }
    EXPECT_GE(static_cast<double>(free), 0.98 * static_cast<double>(ex.misses.size()));
  }
}

TEST_F(Fixture, OneAndTwoThreadsGiveTheSameMap) {
  IntegratorSettings s1, s2;
  s1.threads = 1;
  s2.threads = 2;
  ProbabilisticMap a(grid), b(grid);
  ScanIntegrator i1(s1), i2(s2);
  for (int k = 0; k < 4; ++k) {
    const auto img = test::render(scene, rays, test::orbit_pose(k, 4), static_cast<std::uint64_t>(k), 20u + static_cast<unsigned>(k));
    auto ra = i1.integrate(a, img);
    auto rb = i2.integrate(b, img);
    ASSERT_TRUE(ra && rb);
    EXPECT_EQ(ra->delta.changes, rb->delta.changes);
  }
  EXPECT_TRUE(a.occupancy().same_states(b.occupancy()));
  EXPECT_TRUE(std::equal(a.log_odds().begin(), a.log_odds().end(), b.log_odds().begin()));
}

// The AVX-512 and AVX2 lanes (where the CPU has them) and the scalar walk mark the same voxels:
// same deltas, same log-odds, same ray-step counts.
TEST_F(Fixture, VectorisedAndScalarRayWalksGiveTheSameMap) {
  std::vector<ProbabilisticMap> maps;
  std::vector<ScanIntegrator> integs;
  for (const int lanes : {8, 4, 1}) {
    IntegratorSettings s;
    s.threads = 1;
    s.simd_lanes = lanes;
    maps.emplace_back(grid);
    integs.emplace_back(s);
  }
  for (int k = 0; k < 3; ++k) {
    const auto img = test::render(scene, rays, test::orbit_pose(k, 3), static_cast<std::uint64_t>(k), 40u + static_cast<unsigned>(k));
    std::vector<IntegrationResult> r;
    for (std::size_t v = 0; v < maps.size(); ++v) {
      auto res = integs[v].integrate(maps[v], img);
      ASSERT_TRUE(res);
      r.push_back(std::move(*res));
    }
    for (std::size_t v = 1; v < r.size(); ++v) {
      EXPECT_EQ(r[v].delta.changes, r[0].delta.changes) << v;
      EXPECT_EQ(r[v].stats.ray_steps, r[0].stats.ray_steps) << v;
      EXPECT_EQ(r[v].stats.free_distinct, r[0].stats.free_distinct) << v;
    }
  }
  for (std::size_t v = 1; v < maps.size(); ++v)
    EXPECT_TRUE(std::equal(maps[v].log_odds().begin(), maps[v].log_odds().end(), maps[0].log_odds().begin()));
}

TEST_F(Fixture, NoReturnClearsUpToMaxRangeAndNanOrTooCloseAreSkipped) {
  sensor_model::RangeImage img;
  img.spec = spec;
  img.T_world_sensor = geometry::look_along({0, 0, 0.3}, {1, 0, 0});
  img.ranges_m.assign(static_cast<std::size_t>(spec.pixel_count()), std::numeric_limits<float>::infinity());
  IntegratorSettings s;
  s.max_range_m = 0.8;
  {
    ProbabilisticMap map(grid);
    ScanIntegrator integ(s);
    ASSERT_TRUE(integ.integrate(map, img));
    EXPECT_EQ(map.occupancy().at({0.75, 0, 0.3}), Occupancy::kFree);
    EXPECT_EQ(map.occupancy().at({0.85, 0, 0.3}), Occupancy::kUnknown);
    EXPECT_EQ(map.occupancy().count(Occupancy::kOccupied), 0u);
  }
  {
    s.clear_no_return = false;
    ProbabilisticMap map(grid);
    ScanIntegrator integ(s);
    auto r = integ.integrate(map, img);
    ASSERT_TRUE(r);
    EXPECT_TRUE(r->delta.changes.empty());
    EXPECT_EQ(map.version(), 1u);  // still a version step
  }
  for (const float v : {std::numeric_limits<float>::quiet_NaN(), -std::numeric_limits<float>::infinity(), 0.01f}) {
    auto bad = img;
    std::fill(bad.ranges_m.begin(), bad.ranges_m.end(), v);
    ProbabilisticMap map(grid);
    ScanIntegrator integ;
    auto r = integ.integrate(map, bad);
    ASSERT_TRUE(r);
    EXPECT_TRUE(r->delta.changes.empty()) << v;
    EXPECT_EQ(r->stats.rays_used, 0u);
  }
}

TEST_F(Fixture, ReturnsOnTheRobotAreNotObstacles) {
  const auto img = test::render(scene, rays, test::orbit_pose(0, 1), 0, 3, false);
  // Pretend the object sphere is a robot link (padded by 2 cm).
  const std::vector<Sphere> robot{{Eigen::Vector3d(0.0, 0.0, 0.6), 0.17}};
  ProbabilisticMap map(grid);
  ScanIntegrator integ;
  auto r = integ.integrate(map, img, robot);
  ASSERT_TRUE(r);
  EXPECT_GT(r->stats.rays_self, 5000u);
  std::size_t occupied_near = 0;
  for (std::uint32_t i = 0; i < grid.voxel_count(); ++i)
    if (map.occupancy().at_index(i) == Occupancy::kOccupied && (grid.center(grid.key(i)) - robot[0].center_m).norm() < 0.16) ++occupied_near;  // returns beyond 0.17 lie in voxels centred beyond 0.17 - half diagonal
  EXPECT_EQ(occupied_near, 0u);
  EXPECT_GT(map.occupancy().count(Occupancy::kOccupied), 10000u);  // the wall and floor still are
}

TEST_F(Fixture, SeedFreeMarksSphereVolumesAsAnyUpdate) {
  ProbabilisticMap map(grid);
  ScanIntegrator integ;
  const std::vector<Sphere> robot{{Eigen::Vector3d(0.3, 0.2, 0.4), 0.1}, {Eigen::Vector3d(0.3, 0.2, 0.55), 0.08}};
  auto r = integ.seed_free(map, robot);
  ASSERT_TRUE(r);
  std::size_t inside = 0;
  for (std::uint32_t i = 0; i < grid.voxel_count(); ++i) {
    const Eigen::Vector3d c = grid.center(grid.key(i));
    const bool in = std::any_of(robot.begin(), robot.end(), [&](const Sphere& s) { return (c - s.center_m).norm() <= s.radius_m; });
    inside += in;
    ASSERT_EQ(map.occupancy().at_index(i), in ? Occupancy::kFree : Occupancy::kUnknown);
  }
  EXPECT_EQ(r->delta.changes.size(), inside);
  EXPECT_EQ(r->delta.new_version, 1u);
  // A shrunken copy of the spheres is now known free as a volume.
  std::vector<Sphere> inner = robot;
  for (auto& s : inner) s.radius_m -= 0.02;
  EXPECT_EQ(map.occupancy().spheres(inner), VolumeStatus::kFree);
  EXPECT_EQ(map.occupancy().spheres(robot), VolumeStatus::kUnknown);
  EXPECT_FALSE(integ.seed_free(map, std::vector<Sphere>{{Eigen::Vector3d(NAN, 0, 0), 0.1}}));
}

TEST_F(Fixture, BadInputIsRejectedWithTheMapUnchanged) {
  ProbabilisticMap map(grid);
  ScanIntegrator integ;
  const auto good = test::render(scene, rays, test::orbit_pose(0, 1), 0, 4);
  ASSERT_TRUE(integ.integrate(map, good));
  const auto states = map.occupancy().encode_snapshot();
  const std::vector<std::int8_t> log_odds(map.log_odds().begin(), map.log_odds().end());

  auto wrong_length = good;
  wrong_length.ranges_m.pop_back();
  auto nan_pose = good;
  nan_pose.T_world_sensor.translation().x() = std::numeric_limits<double>::quiet_NaN();
  auto far_pose = good;
  far_pose.T_world_sensor.translation() = Eigen::Vector3d(10.0, 0.0, 1.0);
  auto skewed = good;
  skewed.T_world_sensor.linear() *= 1.5;
  auto bad_spec = good;
  bad_spec.spec.width = 0;
  struct Case {
    const char* name;
    const sensor_model::RangeImage* img;
    ErrorCode code;
  };
  for (const Case& c : {Case{"wrong length", &wrong_length, ErrorCode::kInvalidArgument}, Case{"nan pose", &nan_pose, ErrorCode::kInvalidArgument},
                        Case{"far pose", &far_pose, ErrorCode::kOutOfRange}, Case{"non-rigid", &skewed, ErrorCode::kInvalidArgument},
                        Case{"bad spec", &bad_spec, ErrorCode::kInvalidArgument}}) {
    auto r = integ.integrate(map, *c.img);
    ASSERT_FALSE(r) << c.name;
    EXPECT_EQ(r.error().code, c.code) << c.name << ": " << r.error().describe();
    EXPECT_FALSE(r.error().message.empty());
  }
  EXPECT_FALSE(integ.integrate(map, good, std::vector<Sphere>{{Eigen::Vector3d(0, 0, 0), NAN}}));
  EXPECT_EQ(map.version(), 1u);
  EXPECT_EQ(map.occupancy().encode_snapshot(), states);
  EXPECT_TRUE(std::equal(log_odds.begin(), log_odds.end(), map.log_odds().begin()));
}

TEST(ProbabilisticMap, LogOddsFollowOctomapDefaultsWithClamping) {
  GridSpec g;
  g.dims = {8, 8, 8};
  ProbabilisticMap m(g);
  EXPECT_EQ(m.hit_q(), 27);     // 0.847 * 32
  EXPECT_EQ(m.miss_q(), -13);   // -0.405 * 32
  EXPECT_EQ(m.clamp_min_q(), -64);
  EXPECT_EQ(m.clamp_max_q(), 112);
  const std::vector<std::uint32_t> one{5}, none;
  // Five hits then one miss: still occupied (noise does not flicker it).
  for (int k = 0; k < 5; ++k) m.update(one, none);
  EXPECT_EQ(m.log_odds_at(5), 112);  // clamped
  auto d = m.update(none, one);
  EXPECT_TRUE(d.changes.empty());
  EXPECT_EQ(m.occupancy().at_index(5), Occupancy::kOccupied);
  // Many misses clamp at the minimum, from where 3 hits make it occupied again (2 do not).
  for (int k = 0; k < 50; ++k) m.update(none, one);
  EXPECT_EQ(m.log_odds_at(5), -64);
  m.update(one, none);
  m.update(one, none);
  EXPECT_EQ(m.occupancy().at_index(5), Occupancy::kFree);
  d = m.update(one, none);
  ASSERT_EQ(d.changes.size(), 1u);
  EXPECT_EQ(d.changes[0], std::make_pair(5u, Occupancy::kOccupied));
  // A hit and a miss on one voxel in one update count as a hit.
  const std::vector<std::uint32_t> six{6};
  m.update(six, six);
  EXPECT_EQ(m.log_odds_at(6), 27);
  EXPECT_EQ(m.version(), 60u);
}

// The integrator's brick-ordered update (vector rows on grids whose x size is a multiple of 8,
// scalar otherwise; 1 or 2 threads) equals the sorted-list update voxel for voxel and delta for
// delta, over many random rounds that drive voxels through unknown, both clamps and both states.
TEST(ProbabilisticMap, BrickUpdateEqualsListUpdate) {
  const std::vector<Eigen::Vector3i> grids{{32, 24, 40}, {37, 21, 19}, {16, 16, 16}, {64, 64, 64}};
  for (const auto& dims : grids)
    for (int threads = 1; threads <= 2; ++threads) {
      GridSpec g;
      g.dims = dims;
      ProbabilisticMap ref(g), ours(g);
      BrickBits hits, misses;
      ASSERT_TRUE(hits.reset(g));
      ASSERT_TRUE(misses.reset(g));
      std::mt19937 rng(static_cast<unsigned>(dims.x() * 7 + threads));
      for (int round = 0; round < 40; ++round) {
        // Mostly misses in a moving slab (runs of clamped free space), some hits, some both.
        std::vector<std::uint32_t> h, m;
        const int z0 = static_cast<int>(rng() % static_cast<unsigned>(dims.z()));
        for (int z = 0; z < dims.z(); ++z)
          for (int y = 0; y < dims.y(); ++y)
            for (int x = 0; x < dims.x(); ++x) {
              const unsigned r = rng() % 100;
              const bool near = std::abs(z - z0) < dims.z() / 3;
              const std::uint32_t i = g.index({x, y, z});
              const bool is_miss = near ? r < 70 : r < 3;
              const bool is_hit = r >= 96 || (near && r == 50);
              if (is_miss) {
                m.push_back(i);
                (void)misses.test_and_set(misses.pos(x, y, z));
              }
              if (is_hit) {
                h.push_back(i);
                (void)hits.test_and_set(hits.pos(x, y, z));
              }
            }
        std::size_t missed = 0;
        const MapDelta dr = ref.update(h, m);
        const MapDelta db = ours.update_bricks(hits, misses, threads, &missed);
        ASSERT_EQ(db.base_version, dr.base_version);
        ASSERT_EQ(db.new_version, dr.new_version);
        ASSERT_EQ(db.changes, dr.changes) << "grid " << dims.transpose() << " round " << round;
        std::vector<std::uint32_t> miss_only;
        std::set_difference(m.begin(), m.end(), h.begin(), h.end(), std::back_inserter(miss_only));
        EXPECT_EQ(missed, miss_only.size());
        ASSERT_TRUE(std::equal(ref.log_odds().begin(), ref.log_odds().end(), ours.log_odds().begin()));
        ASSERT_TRUE(ours.occupancy().same_states(ref.occupancy()));
        ASSERT_TRUE(ours.occupancy().summary_consistent()) << "grid " << dims.transpose() << " round " << round;
        EXPECT_EQ(hits.count(), 0u);
        EXPECT_EQ(misses.count(), 0u);
      }
      for (const auto s : {Occupancy::kFree, Occupancy::kOccupied, Occupancy::kUnknown})
        EXPECT_EQ(ours.occupancy().count(s), ref.occupancy().count(s));
      // Summary counts stay exact: volume queries (which skip bricks by their counts) equal those
      // on a snapshot copy, whose counts are rebuilt from the states.
      auto back = OccupancyMap::from_snapshot(ours.occupancy().encode_snapshot());
      ASSERT_TRUE(back);
      std::uniform_real_distribution<double> u(0.0, 1.0);
      for (int q = 0; q < 300; ++q) {
        const Eigen::Vector3d c = g.origin_m + Eigen::Vector3d(u(rng) * dims.x(), u(rng) * dims.y(), u(rng) * dims.z()) * g.voxel_m;
        const Sphere sp{c, u(rng) * 0.06};
        ASSERT_EQ(back->sphere(sp), ours.occupancy().sphere(sp));
        ASSERT_EQ(back->sphere(sp, QueryOptions{true}), ours.occupancy().sphere(sp, QueryOptions{true}));
      }
    }
}

// Brick-ordered positions: every voxel of a non-power-of-two grid has its own bit.
TEST(BrickBits, PositionsAreDistinctAndMarkTheirBrick) {
  GridSpec g;
  g.dims = {13, 9, 17};
  BrickBits b;
  ASSERT_TRUE(b.reset(g));
  std::vector<std::uint32_t> seen;
  for (int z = 0; z < 17; ++z)
    for (int y = 0; y < 9; ++y)
      for (int x = 0; x < 13; ++x) {
        const std::uint32_t p = b.pos(x, y, z);
        EXPECT_FALSE(b.test_and_set(p));
        EXPECT_TRUE(b.test(p));
        EXPECT_TRUE(b.brick_marked(p >> 9));
        EXPECT_EQ(p >> 9, static_cast<std::uint32_t>(x / 8 + b.brick_dims().x() * (y / 8 + b.brick_dims().y() * (z / 8))));
        seen.push_back(p);
      }
  std::sort(seen.begin(), seen.end());
  EXPECT_TRUE(std::adjacent_find(seen.begin(), seen.end()) == seen.end());
  EXPECT_EQ(b.count(), seen.size());
  b.clear();
  EXPECT_EQ(b.count(), 0u);
  GridSpec huge;
  huge.dims = {4096, 4096, 512};
  EXPECT_FALSE(b.reset(huge));
}
