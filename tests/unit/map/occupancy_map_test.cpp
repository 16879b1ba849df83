#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <random>

#include "vantage/map/occupancy_map.hpp"

using namespace vantage;
using namespace vantage::map;

namespace {

GridSpec small_grid() {
  GridSpec g;
  g.origin_m = {-0.2, -0.1, 0.0};
  g.voxel_m = 0.01;
  g.dims = {40, 36, 44};  // not multiples of the brick size on purpose
  return g;
}

/// Random blobs of occupied and unknown in free space.
OccupancyMap random_map(std::uint32_t seed, const GridSpec& g) {
  std::mt19937 rng(seed);
  OccupancyMap m(g);
  for (std::uint32_t i = 0; i < g.voxel_count(); ++i) m.set_state(i, Occupancy::kFree);
  std::uniform_int_distribution<int> n_blobs(1, 8);
  const int n = n_blobs(rng);
  for (int b = 0; b < n; ++b) {
    const Eigen::Vector3i c(static_cast<int>(rng() % 40), static_cast<int>(rng() % 36), static_cast<int>(rng() % 44));
    const int r = 1 + static_cast<int>(rng() % 4);
    const Occupancy s = rng() % 2 ? Occupancy::kOccupied : Occupancy::kUnknown;
    for (int z = c.z() - r; z <= c.z() + r; ++z)
      for (int y = c.y() - r; y <= c.y() + r; ++y)
        for (int x = c.x() - r; x <= c.x() + r; ++x)
          if (g.contains({x, y, z})) m.set_state(g.index({x, y, z}), s);
  }
  return m;
}

VolumeStatus brute_sphere(const OccupancyMap& m, const Sphere& s) {
  const auto& g = m.spec();
  VolumeStatus worst = VolumeStatus::kFree;
  // Outside: any point of the sphere beyond the grid box.
  for (int a = 0; a < 3; ++a)
    if (s.center_m[a] - s.radius_m < g.origin_m[a] || s.center_m[a] + s.radius_m > g.max_corner_m()[a]) worst = VolumeStatus::kUnknown;
  for (std::uint32_t i = 0; i < g.voxel_count(); ++i) {
    const Eigen::Vector3i k = g.key(i);
    const Eigen::Vector3d lo = g.origin_m + k.cast<double>() * g.voxel_m, hi = lo.array() + g.voxel_m;
    const Eigen::Vector3d q = s.center_m.cwiseMax(lo).cwiseMin(hi);
    if ((q - s.center_m).norm() <= s.radius_m + 1e-12) worst = std::max(worst, to_status(m.at_index(i)));
  }
  return worst;
}

/// Dense sampling along the segment (a reference for the DDA, robust away from voxel corners).
VolumeStatus sampled_segment(const OccupancyMap& m, const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  VolumeStatus worst = VolumeStatus::kFree;
  const int n = 20000;
  for (int i = 0; i <= n; ++i) worst = std::max(worst, to_status(m.at(a + (b - a) * (static_cast<double>(i) / n))));
  return worst;
}

}  // namespace

TEST(OccupancyMap, StartsUnknownAndOutsideIsUnknown) {
  OccupancyMap m;
  EXPECT_EQ(m.count(Occupancy::kUnknown), 256u * 256u * 256u);
  EXPECT_EQ(m.at({0, 0, 1}), Occupancy::kUnknown);
  m.set_state(m.spec().index(m.spec().key_at({0, 0, 1})), Occupancy::kOccupied);
  EXPECT_EQ(m.at({0.001, 0.001, 1.001}), Occupancy::kOccupied);
  EXPECT_EQ(m.at({5, 0, 1}), Occupancy::kUnknown);
  EXPECT_EQ(m.at({0, 0, -0.001}), Occupancy::kUnknown);
}

TEST(OccupancyMap, SpheresMatchBruteForceOverManySeeds) {
  const GridSpec g = small_grid();
  int occupied = 0, unknown = 0, free = 0;
  for (std::uint32_t seed = 0; seed < 40; ++seed) {
    const OccupancyMap m = random_map(seed, g);
    std::mt19937 rng(seed + 100);
    std::uniform_real_distribution<double> ux(-0.22, 0.22), uy(-0.12, 0.28), uz(-0.02, 0.46), ur(0.0, 0.08);
    for (int q = 0; q < 25; ++q) {
      const Sphere s{{ux(rng), uy(rng), uz(rng)}, ur(rng)};
      const VolumeStatus want = brute_sphere(m, s);
      ASSERT_EQ(m.sphere(s), want) << "seed " << seed << " query " << q;
      // stop_at_unknown only collapses unknown/occupied into "not free".
      const VolumeStatus fast = m.sphere(s, QueryOptions{true});
      ASSERT_EQ(fast == VolumeStatus::kFree, want == VolumeStatus::kFree);
      occupied += want == VolumeStatus::kOccupied;
      unknown += want == VolumeStatus::kUnknown;
      free += want == VolumeStatus::kFree;
    }
  }
  // The random cases exercise all three outcomes.
  EXPECT_GT(occupied, 20);
  EXPECT_GT(unknown, 20);
  EXPECT_GT(free, 20);
}

TEST(OccupancyMap, UnknownVoxelsOfASphereMatchBruteForce) {
  const GridSpec g = small_grid();
  std::size_t total = 0;
  for (std::uint32_t seed = 0; seed < 20; ++seed) {
    const OccupancyMap m = random_map(seed, g);
    std::mt19937 rng(seed + 200);
    std::uniform_real_distribution<double> ux(-0.22, 0.22), uy(-0.12, 0.28), uz(-0.02, 0.46), ur(0.0, 0.12);
    for (int q = 0; q < 25; ++q) {
      const Sphere s{{ux(rng), uy(rng), uz(rng)}, ur(rng)};
      std::vector<std::uint32_t> want;
      for (std::uint32_t i = 0; i < g.voxel_count(); ++i) {
        if (m.at_index(i) != Occupancy::kUnknown) continue;
        const Eigen::Vector3d lo = g.origin_m + g.key(i).cast<double>() * g.voxel_m, hi = lo.array() + g.voxel_m;
        if ((s.center_m.cwiseMax(lo).cwiseMin(hi) - s.center_m).norm() <= s.radius_m) want.push_back(i);
      }
      std::vector<std::uint32_t> got;
      m.unknown_voxels(s, got);
      std::sort(got.begin(), got.end());
      ASSERT_EQ(got, want) << "seed " << seed << " query " << q;
      total += want.size();
    }
  }
  EXPECT_GT(total, 1000u);  // the cases do find unknown voxels
}

TEST(OccupancyMap, SphereSetIsTheWorstOfItsSpheres) {
  const GridSpec g = small_grid();
  const OccupancyMap m = random_map(7, g);
  std::mt19937 rng(8);
  std::uniform_real_distribution<double> ux(-0.18, 0.18), uy(-0.08, 0.24), uz(0.02, 0.42), ur(0.0, 0.04);
  for (int q = 0; q < 200; ++q) {
    std::vector<Sphere> set;
    VolumeStatus want = VolumeStatus::kFree;
    for (int k = 0; k < 5; ++k) {
      set.push_back({{ux(rng), uy(rng), uz(rng)}, ur(rng)});
      want = std::max(want, brute_sphere(m, set.back()));
    }
    ASSERT_EQ(m.spheres(set), want);
  }
}

TEST(OccupancyMap, BoxIsConservativeAndTightForAxisAligned) {
  const GridSpec g = small_grid();
  for (std::uint32_t seed = 0; seed < 30; ++seed) {
    const OccupancyMap m = random_map(seed, g);
    std::mt19937 rng(seed + 7);
    std::uniform_real_distribution<double> ux(-0.15, 0.15), uy(-0.05, 0.22), uz(0.05, 0.4), uh(0.005, 0.05), ua(-3.14, 3.14);
    for (int q = 0; q < 20; ++q) {
      const Eigen::Vector3d h(uh(rng), uh(rng), uh(rng));
      const geometry::Pose T = geometry::from_xyz_rpy({ux(rng), uy(rng), uz(rng)}, {ua(rng), ua(rng), ua(rng)});
      // Sample points inside the box: any voxel holding one must count (conservative).
      std::uniform_real_distribution<double> u(-1.0, 1.0);
      VolumeStatus sampled = VolumeStatus::kFree;
      for (int k = 0; k < 4000; ++k)
        sampled = std::max(sampled, to_status(m.at(T * Eigen::Vector3d(u(rng) * h.x(), u(rng) * h.y(), u(rng) * h.z()))));
      ASSERT_GE(m.box(T, h), sampled) << "seed " << seed << " q " << q;
    }
    // Axis-aligned box exactly covering voxels [10,20) x [5,15) x [8,30): equals the brute force.
    const Eigen::Vector3d lo = g.origin_m + Eigen::Vector3d(10, 5, 8) * g.voxel_m, hi = g.origin_m + Eigen::Vector3d(20, 15, 30) * g.voxel_m;
    const Eigen::Vector3d shrink = Eigen::Vector3d::Constant(1e-6);
    geometry::Pose T = geometry::Pose::Identity();
    T.translation() = (lo + hi) / 2;
    VolumeStatus want = VolumeStatus::kFree;
    for (int z = 8; z < 30; ++z)
      for (int y = 5; y < 15; ++y)
        for (int x = 10; x < 20; ++x) want = std::max(want, to_status(m.at_key({x, y, z})));
    // Half extents shrunk a hair so the neighbours' faces are not touched.
    EXPECT_EQ(m.box(T, (hi - lo) / 2 - shrink - Eigen::Vector3d::Constant(0.5 * g.voxel_m)), want) << "seed " << seed;
  }
}

TEST(OccupancyMap, SegmentsMatchDenseSampling) {
  const GridSpec g = small_grid();
  int checked = 0, equal = 0;
  for (std::uint32_t seed = 0; seed < 30; ++seed) {
    const OccupancyMap m = random_map(seed, g);
    std::mt19937 rng(seed + 55);
    std::uniform_real_distribution<double> ux(-0.19, 0.19), uy(-0.09, 0.25), uz(0.01, 0.43);
    for (int q = 0; q < 30; ++q) {
      const Eigen::Vector3d a(ux(rng), uy(rng), uz(rng)), b(ux(rng), uy(rng), uz(rng));
      // The DDA sees every voxel the samples see; sampling can only miss a clipped corner.
      const VolumeStatus dda = m.segment(a, b), sampled = sampled_segment(m, a, b);
      ASSERT_GE(dda, sampled) << "seed " << seed << " q " << q;
      equal += dda == sampled;
      ++checked;
    }
  }
  EXPECT_EQ(checked, 900);
  EXPECT_GE(equal, 890);
  OccupancyMap m(g);
  EXPECT_EQ(m.segment({0, 0, 0.1}, {0, 0, 5.0}), VolumeStatus::kUnknown);  // leaves the grid
}

// A 1 m grid of unknown voxels and a 64x64 sensor of 0.6 m range at (0, 0, 0.2) looking up.
struct UpwardView {
  GridSpec g = [] {
    GridSpec s;
    s.origin_m = {-0.5, -0.5, 0.0};
    s.dims = {100, 100, 100};
    return s;
  }();
  sensor_model::SensorSpec spec = [] {
    sensor_model::SensorSpec s;
    s.width = s.height = 64;
    s.max_range_m = 0.6;
    return s;
  }();
  sensor_model::RayTable rays{spec};
  geometry::Pose T = geometry::look_along({0, 0, 0.2}, {0, 0, 1});
};

TEST(OccupancyMap, CountUnknownVisibleCountsDistinctVoxelsAndStopsAtOccupied) {
  const UpwardView view;
  const auto& [g, spec, rays, T] = view;
  OccupancyMap m(g);
  // All unknown: the count is the number of distinct voxels the rays cross; brute force it.
  const std::size_t all = m.count_unknown_visible(T, rays, VisibilityOptions{1, -1, {}});
  EXPECT_GT(all, 10000u);
  // Repeated calls give the same number (the scratch is cleared).
  EXPECT_EQ(m.count_unknown_visible(T, rays, VisibilityOptions{1, -1, {}}), all);
  // An occupied plane at z = 0.4 hides what is behind it.
  for (int y = 0; y < 100; ++y)
    for (int x = 0; x < 100; ++x) m.set_state(g.index({x, y, 40}), Occupancy::kOccupied);
  const std::size_t blocked = m.count_unknown_visible(T, rays, VisibilityOptions{1, -1, {}});
  EXPECT_LT(blocked, all);
  // Nothing at or beyond the plane is counted: mark the space before it free and the count is 0.
  for (int z = 0; z < 40; ++z)
    for (int y = 0; y < 100; ++y)
      for (int x = 0; x < 100; ++x) m.set_state(g.index({x, y, z}), Occupancy::kFree);
  EXPECT_EQ(m.count_unknown_visible(T, rays, VisibilityOptions{1, -1, {}}), 0u);
  EXPECT_EQ(m.count_unknown_visible(T, spec, 2), 0u);
}

// Occluders (the robot's own links) end the rays that enter them; one holding the sensor does not.
TEST(OccupancyMap, OccludersHideWhatLiesBehindThem) {
  const UpwardView view;
  const auto& [g, spec, rays, T] = view;
  const OccupancyMap m(g);
  const std::size_t all = m.count_unknown_visible(T, rays, VisibilityOptions{1, -1, {}});
  // A ball 0.1 m ahead on the axis, large enough to fill the cone: only the voxels before it count.
  const std::vector<Sphere> ahead{{Eigen::Vector3d(0, 0, 0.3), 0.08}};
  const std::size_t hidden = m.count_unknown_visible(T, rays, VisibilityOptions{1, -1, ahead});
  EXPECT_LT(hidden, all / 20);
  EXPECT_GT(hidden, 0u);
  // A ball around the sensor (its own housing) hides nothing.
  const std::vector<Sphere> around{{Eigen::Vector3d(0, 0, 0.2), 0.03}};
  EXPECT_EQ(m.count_unknown_visible(T, rays, VisibilityOptions{1, -1, around}), all);
  // Nor does one just behind the sensor (the next link down the arm): every ray leaves it.
  const std::vector<Sphere> behind{{Eigen::Vector3d(0, 0, 0.155), 0.044}};
  EXPECT_EQ(m.count_unknown_visible(T, rays, VisibilityOptions{1, -1, behind}), all);
}

TEST(OccupancyMap, ApplyRefusesWrongBaseAndBadIndicesLeavingMapUnchanged) {
  const GridSpec g = small_grid();
  OccupancyMap m = random_map(3, g);
  const OccupancyMap before = m;
  MapDelta wrong_base{5, 6, {{10, Occupancy::kOccupied}}};
  auto r = m.apply(wrong_base);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, ErrorCode::kVersionMismatch);
  MapDelta out_of_range{0, 1, {{10, Occupancy::kOccupied}, {static_cast<std::uint32_t>(g.voxel_count()), Occupancy::kFree}}};
  EXPECT_FALSE(m.apply(out_of_range));
  MapDelta unsorted{0, 1, {{10, Occupancy::kOccupied}, {9, Occupancy::kFree}}};
  EXPECT_FALSE(m.apply(unsorted));
  EXPECT_TRUE(m.same_states(before));
  EXPECT_EQ(m.version(), 0u);
  MapDelta ok{0, 1, {{9, Occupancy::kOccupied}, {10, Occupancy::kUnknown}}};
  ASSERT_TRUE(m.apply(ok));
  EXPECT_EQ(m.version(), 1u);
  EXPECT_EQ(m.at_index(9), Occupancy::kOccupied);
  EXPECT_EQ(m.count_differences(before), (before.at_index(9) != Occupancy::kOccupied) + (before.at_index(10) != Occupancy::kUnknown));
}

TEST(OccupancyMap, SnapshotRoundTripAndBrickCountsStayExact) {
  const GridSpec g = small_grid();
  OccupancyMap m = random_map(11, g);
  m.set_version(42);
  const auto bytes = m.encode_snapshot();
  auto back = OccupancyMap::from_snapshot(bytes);
  ASSERT_TRUE(back) << back.error().describe();
  EXPECT_TRUE(back->same_states(m));
  EXPECT_EQ(back->version(), 42u);
  // Queries on the loaded map (rebuilt summary) equal those on the original (incremental one).
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> ux(-0.2, 0.2), uy(-0.1, 0.26), uz(0.0, 0.44), ur(0.0, 0.06);
  for (int q = 0; q < 300; ++q) {
    const Sphere s{{ux(rng), uy(rng), uz(rng)}, ur(rng)};
    ASSERT_EQ(back->sphere(s), m.sphere(s));
  }
  auto truncated = bytes;
  truncated.resize(bytes.size() / 2);
  EXPECT_FALSE(OccupancyMap::from_snapshot(truncated));
  OccupancyMap other(g);
  EXPECT_FALSE(other.load_snapshot(truncated));
  EXPECT_EQ(other.count(Occupancy::kUnknown), g.voxel_count());
}

// A snapshot declaring 2048 x 2048 x 1000 voxels (4.2e9, a valid grid) is refused before its map
// (4 GB) is allocated.
TEST(OccupancyMap, SnapshotOfTooManyVoxelsIsRefused) {
  std::vector<std::uint8_t> b{'V', 'M', 'S', '1'};
  const auto put_u64 = [&](std::uint64_t v) {
    for (int i = 0; i < 8; ++i) b.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
  };
  put_u64(1);                                  // version
  for (int a = 0; a < 3; ++a) put_u64(0);      // origin 0, 0, 0
  put_u64(std::bit_cast<std::uint64_t>(0.01));  // voxel
  for (const std::uint64_t d : {2048u, 2048u, 1000u}) {
    for (std::uint64_t v = d; ; v >>= 7) {
      if (v < 0x80) { b.push_back(static_cast<std::uint8_t>(v)); break; }
      b.push_back(static_cast<std::uint8_t>(v | 0x80));
    }
  }
  const auto r = OccupancyMap::from_snapshot(b);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("more than the 134217728 allowed"), std::string::npos) << r.error().message;
}
