// The coverage estimate's parts, counted exactly on a hand-made map: each possibly unseen cell
// once, in the first part that claims it, and none that holds a model point.
#include <gtest/gtest.h>

#include "vantage/nbv/coverage.hpp"

#include <cmath>

namespace vantage::nbv {
namespace {

map::OccupancyMap small_map() {
  map::GridSpec spec;
  spec.origin_m = Eigen::Vector3d::Zero();
  spec.voxel_m = 0.01;
  spec.dims = {32, 32, 32};
  return map::OccupancyMap(spec);
}

void set(map::OccupancyMap& m, const Eigen::Vector3i& key, map::Occupancy state) { m.set_state(m.spec().index(key), state); }

TEST(Coverage, EachPossiblyUnseenCellCountsOnceAndNeverOverAModelPoint) {
  map::OccupancyMap m = small_map();
  const Eigen::AlignedBox3d roi(Eigen::Vector3d::Constant(0.05), Eigen::Vector3d::Constant(0.25));
  const double spacing = 0.02;
  // One free voxel at (10,10,10): its six unknown neighbours are the frontier, in cells (4,5,5),
  // (5,4,5), (5,5,4) and (5,5,5).
  set(m, {10, 10, 10}, map::Occupancy::kFree);
  // Surface the model lacks, far from it (cell (10,10,10)), and next to it (cell (6,5,5)).
  set(m, {20, 20, 20}, map::Occupancy::kOccupied);
  set(m, {12, 10, 10}, map::Occupancy::kOccupied);
  // A model point in cell (5,5,5), and one outside the ROI (ignored).
  const std::vector<Eigen::Vector3f> model = {{0.105f, 0.105f, 0.105f}, {0.3f, 0.3f, 0.3f}};
  // Targets: one in the model's cell (not unseen), two in cell (8,8,8) (once), one in the frontier
  // cell (4,5,5) (claimed as a target, so the frontier keeps two).
  const std::vector<Eigen::Vector3d> targets = {{0.105, 0.105, 0.105}, {0.165, 0.165, 0.165}, {0.17, 0.17, 0.17}, {0.09, 0.105, 0.105}};
  const CoverageEstimate e = estimate_coverage(model, targets, m, roi, spacing);
  EXPECT_EQ(e.model_cells, 1u);
  EXPECT_EQ(e.target_cells, 2u);
  EXPECT_EQ(e.frontier_cells, 2u);
  EXPECT_EQ(e.map_only_cells, 1u);
  EXPECT_DOUBLE_EQ(e.value(), 1.0 / 6.0);
}

// The stall: the map holds the object's surface (scans were integrated) but the model holds only
// the first scan. The estimate must stay low, however much of the map is known.
TEST(Coverage, SurfaceInTheMapButNotInTheModelKeepsTheEstimateLow) {
  map::OccupancyMap m = small_map();
  const Eigen::AlignedBox3d roi(Eigen::Vector3d::Constant(0.05), Eigen::Vector3d::Constant(0.25));
  // A wall of occupied voxels at x = 15 over y, z in 5..24, everything else known free.
  for (int z = 0; z < 32; ++z)
    for (int y = 0; y < 32; ++y)
      for (int x = 0; x < 32; ++x)
        set(m, {x, y, z}, x == 15 && y >= 5 && y < 25 && z >= 5 && z < 25 ? map::Occupancy::kOccupied : map::Occupancy::kFree);
  std::vector<Eigen::Vector3f> all, quarter;
  for (int z = 5; z < 25; ++z)
    for (int y = 5; y < 25; ++y) {
      const Eigen::Vector3f p(0.155f, 0.01f * static_cast<float>(y) + 0.005f, 0.01f * static_cast<float>(z) + 0.005f);
      all.push_back(p);
      if (y < 10 && z < 15) quarter.push_back(p);
    }
  const CoverageEstimate full = estimate_coverage(all, {}, m, roi, 0.02);
  EXPECT_EQ(full.unseen_cells(), 0u);
  EXPECT_DOUBLE_EQ(full.value(), 1.0);
  const CoverageEstimate frozen = estimate_coverage(quarter, {}, m, roi, 0.02);
  EXPECT_EQ(frozen.frontier_cells, 0u);
  EXPECT_EQ(frozen.target_cells, 0u);
  EXPECT_GT(frozen.map_only_cells, 0u);
  EXPECT_LT(frozen.value(), 0.5);
}

// Frontier looks: a wall of occupied voxels at z = 15 over x, y in 5..24 with an unknown layer
// behind it (z = 16) and free space everywhere else; the sensor below it looks up (+z).
struct WallScene {
  map::OccupancyMap m = small_map();
  Eigen::AlignedBox3d roi{Eigen::Vector3d::Constant(0.05), Eigen::Vector3d::Constant(0.25)};
  geometry::Pose T_world_sensor = geometry::Pose(Eigen::Translation3d(0.15, 0.15, 0.02));
  sensor_model::SensorSpec spec;
  WallScene() {
    spec.width = spec.height = 64;
    for (int z = 0; z < 32; ++z)
      for (int y = 0; y < 32; ++y)
        for (int x = 0; x < 32; ++x) {
          const bool wall = y >= 5 && y < 25 && x >= 5 && x < 25;
          set(m, {x, y, z}, wall && z == 15 ? map::Occupancy::kOccupied : wall && z == 16 ? map::Occupancy::kUnknown : map::Occupancy::kFree);
        }
  }
  // Each pixel returns from the plane z = plane_z (the wall's face at 0.15, or an occluder below it).
  sensor_model::RangeImage image(double plane_z) const {
    sensor_model::RangeImage img;
    img.spec = spec;
    img.T_world_sensor = T_world_sensor;
    img.ranges_m.resize(static_cast<std::size_t>(spec.pixel_count()));
    for (int v = 0; v < spec.height; ++v)
      for (int u = 0; u < spec.width; ++u) {
        const Eigen::Vector3d d = sensor_model::ray_direction(spec, u, v);
        img.ranges_m[static_cast<std::size_t>(v * spec.width + u)] = static_cast<float>((plane_z - 0.02) / d.z());
      }
    return img;
  }
  // The angle between the sensor's axis and the ray to the unknown voxel (x, y, 16).
  double angle_to(int x, int y) const {
    const Eigen::Vector3d v = m.spec().center({x, y, 16}) - T_world_sensor.translation();
    return std::acos(v.normalized().z());
  }
};

TEST(Coverage, FrontierVoxelsLookedAtTwiceJustBehindSeenSurfaceAreGivenUp) {
  WallScene w;
  const CoverageEstimate before = estimate_coverage({}, {}, w.m, w.roi, 0.02);
  ASSERT_GT(before.frontier_cells, 0u);
  FrontierLooks looks(2, 0.03);
  const auto img = w.image(0.15);  // the wall's face, 1.5 cm in front of the unknown layer
  EXPECT_GT(looks.add_scan(img, w.T_world_sensor, w.m, w.roi), 0u);
  const CoverageEstimate once = estimate_coverage({}, {}, w.m, w.roi, 0.02, &looks);
  EXPECT_EQ(once.given_up_cells, 0u);  // one look is not enough
  EXPECT_EQ(once.frontier_cells, before.frontier_cells);
  looks.add_scan(img, w.T_world_sensor, w.m, w.roi);
  const double half_fov = 0.5 * w.spec.fov_rad;
  int inside = 0;
  for (int y = 5; y < 25; ++y)
    for (int x = 5; x < 25; ++x) {
      const bool given_up = looks.given_up(static_cast<std::uint32_t>(w.m.spec().index({x, y, 16})));
      const double a = w.angle_to(x, y);
      if (a < 0.9 * half_fov) {
        EXPECT_TRUE(given_up) << x << " " << y;  // well inside the cone
      } else if (a > 1.1 * half_fov) {
        EXPECT_FALSE(given_up) << x << " " << y;  // well outside it
      }
      inside += given_up;
    }
  EXPECT_GT(inside, 0);
  const CoverageEstimate twice = estimate_coverage({}, {}, w.m, w.roi, 0.02, &looks);
  EXPECT_GT(twice.given_up_cells, 0u);
  EXPECT_LT(twice.frontier_cells, before.frontier_cells);
  // A cell counts once, as given up or as frontier (it is frontier while one voxel is not given up).
  EXPECT_LE(twice.frontier_cells + twice.given_up_cells, before.frontier_cells);
  EXPECT_GE(twice.frontier_cells + twice.given_up_cells + 4, before.frontier_cells);
  // 0: never.
  FrontierLooks never(0, 0.03);
  for (int i = 0; i < 3; ++i) never.add_scan(img, w.T_world_sensor, w.m, w.roi);
  EXPECT_EQ(estimate_coverage({}, {}, w.m, w.roi, 0.02, &never).frontier_cells, before.frontier_cells);
}

TEST(Coverage, AFartherOccluderOrALookAwayIsNoLook) {
  WallScene w;
  FrontierLooks looks(1, 0.03);
  // An occluder 6 cm in front of the unknown layer: another view may see past it.
  EXPECT_EQ(looks.add_scan(w.image(0.105), w.T_world_sensor, w.m, w.roi), 0u);
  // Looking down, away from the wall.
  geometry::Pose down = w.T_world_sensor;
  down.linear() = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()).toRotationMatrix();
  EXPECT_EQ(looks.add_scan(w.image(0.15), down, w.m, w.roi), 0u);
  EXPECT_EQ(estimate_coverage({}, {}, w.m, w.roi, 0.02, &looks).given_up_cells, 0u);
  EXPECT_EQ(looks.tracked(), 0u);
}

TEST(Coverage, AVoxelThatLeavesTheFrontierStartsAgain) {
  WallScene w;
  FrontierLooks looks(2, 0.03);
  const auto img = w.image(0.15);
  const std::uint32_t centre = static_cast<std::uint32_t>(w.m.spec().index({15, 15, 16}));
  looks.add_scan(img, w.T_world_sensor, w.m, w.roi);
  // Seen occupied, then unknown again (e.g. a map reset): its one look is forgotten.
  set(w.m, {15, 15, 16}, map::Occupancy::kOccupied);
  looks.add_scan(img, w.T_world_sensor, w.m, w.roi);
  set(w.m, {15, 15, 16}, map::Occupancy::kUnknown);
  looks.add_scan(img, w.T_world_sensor, w.m, w.roi);
  EXPECT_FALSE(looks.given_up(centre));
  looks.add_scan(img, w.T_world_sensor, w.m, w.roi);
  EXPECT_TRUE(looks.given_up(centre));
}

}  // namespace
}  // namespace vantage::nbv
