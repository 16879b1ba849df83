#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>

#include "octomap_reference.hpp"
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

std::string slurp(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

/// Random map: a few uniform boxes (one log-odds each, some beyond the clamps), scattered voxels
/// of random log-odds and scattered unknown ones; `levels` distinct box values at most.
ProbabilisticMap random_map(const GridSpec& g, std::uint32_t seed, int levels) {
  std::mt19937 rng(seed);
  ProbabilisticMap map(g);
  std::uniform_int_distribution<int> q_of(-127, 127), level_of(0, levels - 1);
  std::vector<std::int8_t> box_q(static_cast<std::size_t>(levels));
  for (auto& q : box_q) q = static_cast<std::int8_t>(q_of(rng));
  for (int b = 0; b < 4; ++b) {
    Eigen::Vector3i lo, hi;
    for (int a = 0; a < 3; ++a) {
      std::uniform_int_distribution<int> c(0, g.dims[a]);
      lo[a] = c(rng);
      hi[a] = c(rng);
      if (lo[a] > hi[a]) std::swap(lo[a], hi[a]);
    }
    const std::int8_t q = box_q[static_cast<std::size_t>(level_of(rng))];
    for (int z = lo.z(); z < hi.z(); ++z)
      for (int y = lo.y(); y < hi.y(); ++y)
        for (int x = lo.x(); x < hi.x(); ++x) map.set_log_odds(g.index({x, y, z}), q);
  }
  std::uniform_int_distribution<std::uint32_t> voxel(0, static_cast<std::uint32_t>(g.voxel_count() - 1));
  for (std::size_t k = 0; k < g.voxel_count() / 50; ++k) map.set_log_odds(voxel(rng), static_cast<std::int8_t>(q_of(rng)));
  for (std::size_t k = 0; k < g.voxel_count() / 50; ++k) map.set_log_odds(voxel(rng), ProbabilisticMap::kUnknownLogOdds);
  return map;
}

}  // namespace

TEST(OctomapIo, TopDownBuildWritesTheSameFilesAsPerVoxelInsertion) {
  // Odd sizes and origins (on the lattice, not on tree cubes), every writer and format, many seeds.
  const std::array<Eigen::Vector3d, 4> origins{Eigen::Vector3d{-1.28, -1.28, 0.0}, Eigen::Vector3d{-0.37, 0.05, 0.11},
                                               Eigen::Vector3d{0.0, 0.0, 0.0}, Eigen::Vector3d{0.63, -0.01, -0.33}};
  int files = 0;
  for (std::uint32_t seed = 0; seed < 12; ++seed) {
    GridSpec g;
    g.voxel_m = 0.01;
    g.origin_m = origins[seed % origins.size()];
    g.dims = {37 + static_cast<int>(seed) * 3, 29 + static_cast<int>(seed % 5) * 7, 41 - static_cast<int>(seed % 3) * 9};
    const ProbabilisticMap map = random_map(g, seed, seed % 2 == 0 ? 1 : 6);
    for (const char* ext : {".bt", ".ot"}) {
      const auto ours = temp_file(std::string("ours") + ext), ref = temp_file(std::string("ref") + ext);
      ASSERT_TRUE(write_octomap(map, ours));
      ASSERT_TRUE(test::reference_write_octomap(map, ref));
      EXPECT_EQ(slurp(ours), slurp(ref)) << "probabilistic " << ext << " seed " << seed;
      ASSERT_TRUE(write_octomap(map.occupancy(), ours));
      ASSERT_TRUE(test::reference_write_octomap(map.occupancy(), ref));
      EXPECT_EQ(slurp(ours), slurp(ref)) << "three-state " << ext << " seed " << seed;
      files += 2;
      std::filesystem::remove(ours);
      std::filesystem::remove(ref);
    }
  }
  EXPECT_EQ(files, 48);
  // An empty map (no known voxel) writes an empty tree either way.
  const ProbabilisticMap empty(GridSpec{{0.0, 0.0, 0.0}, 0.01, {20, 20, 20}});
  const auto ours = temp_file("empty_ours.bt"), ref = temp_file("empty_ref.bt");
  ASSERT_TRUE(write_octomap(empty, ours));
  ASSERT_TRUE(test::reference_write_octomap(empty, ref));
  EXPECT_EQ(slurp(ours), slurp(ref));
  std::filesystem::remove(ours);
  std::filesystem::remove(ref);
}

TEST(OctomapIo, FullGridWithLargeFreeRegionRoundTrips) {
  // The default 256^3 grid after a long run: ~12 M free voxels, scattered occupied ones.
  const GridSpec g;
  OccupancyMap map(g);
  for (int z = 0; z < 216; ++z)
    for (int y = 8; y < 244; ++y)
      for (int x = 8; x < 244; ++x) map.set_state(g.index({x, y, z}), Occupancy::kFree);
  std::mt19937 rng(7);
  std::uniform_int_distribution<std::uint32_t> voxel(0, static_cast<std::uint32_t>(g.voxel_count() - 1));
  for (int k = 0; k < 20000; ++k) map.set_state(voxel(rng), Occupancy::kOccupied);
  const std::size_t n_free = map.count(Occupancy::kFree), n_occ = map.count(Occupancy::kOccupied);
  ASSERT_GT(n_free, 11'900'000u);
  const auto file = temp_file("full.bt");
  const auto t0 = std::chrono::steady_clock::now();
  ASSERT_TRUE(write_octomap(map, file));
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  std::printf("write_octomap .bt: 256^3 grid, %zu free + %zu occupied voxels: %.1f ms, %zu bytes\n", n_free, n_occ, ms,
              static_cast<std::size_t>(std::filesystem::file_size(file)));
  auto back = read_octomap(file, g);
  ASSERT_TRUE(back) << back.error().describe();
  EXPECT_EQ(back->occupancy().count_differences(map), 0u);
  EXPECT_EQ(back->occupancy().count(Occupancy::kFree), n_free);
  EXPECT_EQ(back->occupancy().count(Occupancy::kOccupied), n_occ);
  std::filesystem::remove(file);
}

TEST(OctomapIo, FullGridWithVaryingLogOddsKeepsThemThroughOt) {
  // Log-odds that vary by slab and voxel: the build recurses to single voxels where they differ.
  const GridSpec g;
  ProbabilisticMap map(g);
  std::mt19937 rng(11);
  const int lo_q = map.clamp_min_q(), hi_q = map.clamp_max_q();
  std::uniform_int_distribution<int> q_of(lo_q, hi_q);
  for (int z = 0; z < 200; ++z) {
    const auto slab_q = static_cast<std::int8_t>(lo_q + (z / 16) * 5);
    for (int y = 0; y < 256; ++y)
      for (int x = 0; x < 256; ++x) map.set_log_odds(g.index({x, y, z}), slab_q);
  }
  std::uniform_int_distribution<std::uint32_t> voxel(0, static_cast<std::uint32_t>(g.voxel_count() - 1));
  for (int k = 0; k < 50000; ++k) map.set_log_odds(voxel(rng), static_cast<std::int8_t>(q_of(rng)));
  for (int k = 0; k < 5000; ++k) map.set_log_odds(voxel(rng), ProbabilisticMap::kUnknownLogOdds);
  for (const char* ext : {".ot", ".bt"}) {
    const auto file = temp_file(std::string("varying") + ext);
    const auto t0 = std::chrono::steady_clock::now();
    ASSERT_TRUE(write_octomap(map, file));
    const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    std::printf("write_octomap %s: 256^3 grid, varying log-odds: %.1f ms, %zu bytes\n", ext, ms,
                static_cast<std::size_t>(std::filesystem::file_size(file)));
    auto back = read_octomap(file, g);
    ASSERT_TRUE(back) << back.error().describe();
    EXPECT_EQ(back->occupancy().count_differences(map.occupancy()), 0u) << ext;
    if (std::string(ext) == ".ot") {
      EXPECT_TRUE(std::equal(map.log_odds().begin(), map.log_odds().end(), back->log_odds().begin()));
    }
    std::filesystem::remove(file);
  }
}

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

// OctoMap's readers go on past the end of a cut or corrupt tree and build nodes without end (the
// fuzzer's inputs, tests/fuzz/regressions/octomap, grew to 2 GB): the tree data is walked first.
TEST(OctomapIo, CutOrCorruptTreesAreRefusedBeforeOctoMapReadsThem) {
  const ProbabilisticMap map = scanned_map();
  for (const std::string ext : {"bt", "ot"}) {
    const auto file = temp_file("cut." + ext);
    ASSERT_TRUE(write_octomap(map, file));
    std::string bytes;
    {
      std::ifstream in(file, std::ios::binary);
      bytes.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
    }
    std::ofstream(file, std::ios::binary | std::ios::trunc) << bytes.substr(0, bytes.size() / 2);
    auto back = read_octomap(file, map.spec());
    ASSERT_FALSE(back) << ext;
    EXPECT_NE(back.error().message.find("the tree data ends at byte"), std::string::npos) << back.error().message;
    // Inner nodes nested below the tree's 16 levels: every child of every node an inner one.
    const std::size_t data = bytes.find("data\n") + 5;
    std::string deep = bytes.substr(0, data) + std::string(ext == "bt" ? 40 : 100, ext == "bt" ? '\xff' : '\x01');
    std::ofstream(file, std::ios::binary | std::ios::trunc) << deep;
    back = read_octomap(file, map.spec());
    ASSERT_FALSE(back) << ext;
    EXPECT_NE(back.error().message.find("level"), std::string::npos) << back.error().message;
    std::filesystem::remove(file);
  }
}
