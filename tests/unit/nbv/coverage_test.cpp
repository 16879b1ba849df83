// The coverage estimate's parts, counted exactly on a hand-made map: each possibly unseen cell
// once, in the first part that claims it, and none that holds a model point.
#include <gtest/gtest.h>

#include "vantage/nbv/coverage.hpp"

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

}  // namespace
}  // namespace vantage::nbv
