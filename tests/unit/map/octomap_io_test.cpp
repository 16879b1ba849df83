#include <gtest/gtest.h>

#include <filesystem>

#include "synthetic_scan.hpp"
#include "vantage/map/octomap_io.hpp"
#include "vantage/map/scan_integrator.hpp"

using namespace vantage;
using namespace vantage::map;

namespace {

/// A few scans on a 2 cm grid (128^3) so the OctoMap writes stay quick.
ProbabilisticMap scanned_map() {
  GridSpec g;
  g.voxel_m = 0.02;
  g.dims = {128, 128, 128};
  ProbabilisticMap map(g);
  sensor_model::SensorSpec spec;
  spec.width = spec.height = 128;
  const sensor_model::RayTable rays(spec);
  const auto scene = test::object_and_backdrop();
  ScanIntegrator integ;
  for (int k = 0; k < 3; ++k)
    (void)integ.integrate(map, test::render(scene, rays, test::orbit_pose(k, 3), static_cast<std::uint64_t>(k), 40u + static_cast<unsigned>(k)));
  return map;
}

std::filesystem::path temp_file(const std::string& name) {
  return std::filesystem::temp_directory_path() / (std::to_string(::getpid()) + "_" + name);
}

}  // namespace

TEST(OctomapIo, BinaryAndFullRoundTripsKeepEveryVoxelState) {
  const ProbabilisticMap map = scanned_map();
  ASSERT_GT(map.occupancy().count(Occupancy::kOccupied), 1000u);
  ASSERT_GT(map.occupancy().count(Occupancy::kFree), 10000u);
  for (const char* ext : {".bt", ".ot"}) {
    const auto file = temp_file(std::string("map") + ext);
    ASSERT_TRUE(write_octomap(map, file)) << ext;
    auto back = read_octomap(file, map.spec());
    ASSERT_TRUE(back) << back.error().describe();
    EXPECT_EQ(back->occupancy().count_differences(map.occupancy()), 0u) << ext;
    if (std::string(ext) == ".ot") {
      // The full format keeps the log-odds themselves.
      EXPECT_TRUE(std::equal(map.log_odds().begin(), map.log_odds().end(), back->log_odds().begin()));
    }
    std::filesystem::remove(file);
  }
}

TEST(OctomapIo, ThreeStateMapRoundTripsThroughBt) {
  const ProbabilisticMap map = scanned_map();
  const auto file = temp_file("states.bt");
  ASSERT_TRUE(write_octomap(map.occupancy(), file));
  auto back = read_octomap(file, map.spec());
  ASSERT_TRUE(back);
  EXPECT_EQ(back->occupancy().count_differences(map.occupancy()), 0u);
  std::filesystem::remove(file);
}

TEST(OctomapIo, BadPathsAndGridsAreErrors) {
  const ProbabilisticMap map = scanned_map();
  EXPECT_FALSE(write_octomap(map, temp_file("map.txt")));
  EXPECT_FALSE(write_octomap(map, "/nonexistent/dir/map.bt"));
  EXPECT_FALSE(read_octomap(temp_file("missing.bt"), map.spec()));
  GridSpec off_lattice = map.spec();
  off_lattice.origin_m.x() += 0.005;
  ProbabilisticMap shifted(off_lattice);
  EXPECT_FALSE(write_octomap(shifted, temp_file("shifted.bt")));
}
