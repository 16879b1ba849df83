#include <gtest/gtest.h>

#include <cstdio>

#include "synthetic_scan.hpp"
#include "vantage/map/map_replica.hpp"
#include "vantage/map/probabilistic_map.hpp"
#include "vantage/map/scan_integrator.hpp"

using namespace vantage;
using namespace vantage::map;

namespace {

/// 20 scans of the benchmark scene around the object, integrated into one primary, with the
/// encoded delta of each scan (what the MapDelta message carries).
struct ScanRun {
  ProbabilisticMap primary;
  std::vector<std::vector<std::uint8_t>> deltas;
  std::vector<std::vector<std::uint8_t>> snapshots;  // primary snapshot after each scan
};

const ScanRun& run20() {
  static const ScanRun run = [] {
    ScanRun r{ProbabilisticMap(GridSpec{}), {}, {}};
    const sensor_model::SensorSpec spec;
    const sensor_model::RayTable rays(spec);
    const auto scene = test::object_and_backdrop();
    ScanIntegrator integ;
    auto seed = integ.seed_free(r.primary, std::vector<Sphere>{{Eigen::Vector3d(0.0, -1.1, 0.3), 0.12}});
    if (!seed) throw std::runtime_error(seed.error().describe());
    r.deltas.push_back(encode(seed->delta));
    r.snapshots.push_back(r.primary.occupancy().encode_snapshot());
    std::printf("delta bytes per update (seed, then 20 scans):\n  seed: %zu B (%zu changes)\n", r.deltas.back().size(), seed->delta.changes.size());
    for (int k = 0; k < 20; ++k) {
      const auto img = test::render(scene, rays, test::orbit_pose(k, 20), static_cast<std::uint64_t>(k), 500u + static_cast<unsigned>(k));
      auto res = integ.integrate(r.primary, img);
      if (!res) throw std::runtime_error(res.error().describe());
      r.deltas.push_back(encode(res->delta));
      r.snapshots.push_back(r.primary.occupancy().encode_snapshot());
      std::printf("  scan %2d: %7zu B for %7zu changes (raw pairs %zu B), %.1f ms\n", k, r.deltas.back().size(), res->delta.changes.size(),
                  res->delta.changes.size() * 5, res->stats.total_ms);
    }
    std::printf("  snapshot after 20 scans: %zu B\n", r.snapshots.back().size());
    return r;
  }();
  return run;
}

}  // namespace

TEST(MapReplica, FedOnlyDeltasEqualsThePrimaryVoxelForVoxel) {
  const ScanRun& r = run20();
  MapReplica replica;
  for (const auto& d : r.deltas) {
    auto out = replica.on_delta(d);
    ASSERT_TRUE(out) << out.error().describe();
    ASSERT_EQ(*out, MapReplica::Outcome::kApplied);
  }
  EXPECT_EQ(replica.version(), r.primary.version());
  EXPECT_EQ(replica.version(), 21u);
  EXPECT_EQ(replica.map().count_differences(r.primary.occupancy()), 0u);
  EXPECT_TRUE(replica.map().same_states(r.primary.occupancy()));
  // Re-delivery of an old delta is ignored.
  auto again = replica.on_delta(r.deltas[3]);
  ASSERT_TRUE(again);
  EXPECT_EQ(*again, MapReplica::Outcome::kStale);
}

TEST(MapReplica, JoinsAfterScanTenFromASnapshot) {
  const ScanRun& r = run20();
  MapReplica replica;
  // It first sees the delta of scan 11 (no base): a gap, held.
  auto first = replica.on_delta(r.deltas[11]);
  ASSERT_TRUE(first);
  EXPECT_EQ(*first, MapReplica::Outcome::kHeld);
  EXPECT_TRUE(replica.needs_snapshot());
  // The durable snapshot published after scan 10 arrives, then the rest of the deltas.
  auto snap = replica.on_snapshot(r.snapshots[10]);
  ASSERT_TRUE(snap);
  EXPECT_EQ(*snap, MapReplica::Outcome::kLoaded);
  EXPECT_FALSE(replica.needs_snapshot());
  EXPECT_EQ(replica.version(), 12u);  // snapshot at 11 plus the held delta 11 -> 12
  for (std::size_t k = 12; k < r.deltas.size(); ++k) {
    auto out = replica.on_delta(r.deltas[k]);
    ASSERT_TRUE(out);
    ASSERT_EQ(*out, MapReplica::Outcome::kApplied);
  }
  EXPECT_EQ(replica.map().count_differences(r.primary.occupancy()), 0u);
  EXPECT_EQ(replica.version(), r.primary.version());
}

TEST(MapReplica, DroppedDeltaIsDetectedAndRepairedFromASnapshot) {
  const ScanRun& r = run20();
  MapReplica replica;
  for (std::size_t k = 0; k < r.deltas.size(); ++k) {
    if (k == 7) continue;  // lost on the wire
    auto out = replica.on_delta(r.deltas[k]);
    ASSERT_TRUE(out);
    if (k < 7) EXPECT_EQ(*out, MapReplica::Outcome::kApplied);
    else EXPECT_EQ(*out, MapReplica::Outcome::kHeld) << k;
  }
  EXPECT_TRUE(replica.needs_snapshot());
  EXPECT_EQ(replica.gaps_detected(), 1u);
  EXPECT_EQ(replica.version(), 7u);
  // A snapshot older than the gap does not repair it; the held deltas do once it is bridged.
  auto snap = replica.on_snapshot(r.snapshots[9]);  // version 10
  ASSERT_TRUE(snap);
  EXPECT_EQ(*snap, MapReplica::Outcome::kLoaded);
  EXPECT_FALSE(replica.needs_snapshot());
  EXPECT_EQ(replica.version(), r.primary.version());
  EXPECT_EQ(replica.map().count_differences(r.primary.occupancy()), 0u);
}

TEST(MapReplica, ADeltaForAnUnknownBaseNeverChangesTheMap) {
  const ScanRun& r = run20();
  OccupancyMap m;
  auto d = decode(r.deltas[5]);
  ASSERT_TRUE(d);
  auto res = m.apply(*d);
  ASSERT_FALSE(res);
  EXPECT_EQ(res.error().code, ErrorCode::kVersionMismatch);
  EXPECT_EQ(m.count(Occupancy::kUnknown), m.spec().voxel_count());
  EXPECT_EQ(m.version(), 0u);
  MapReplica replica;
  std::vector<std::uint8_t> garbage(r.deltas[5].begin(), r.deltas[5].begin() + 10);
  EXPECT_FALSE(replica.on_delta(garbage));
  EXPECT_FALSE(replica.on_snapshot(garbage));
  EXPECT_EQ(replica.version(), 0u);
}
