// The mapping node over real DDS participants in one process (label dds): a client publishes range
// images and keeps a MapReplica from the node's snapshots and deltas; the replica must equal the
// node's map voxel for voxel, bad scans produce no delta, and the final map file is written.
#include <gtest/gtest.h>

#include <filesystem>

#include "mapping_node.hpp"
#include "synthetic_scan.hpp"
#include "vantage/dds/convert.hpp"
#include "vantage/dds/domain.hpp"
#include "vantage/map/map_replica.hpp"
#include "vantage/map/octomap_io.hpp"

namespace vantage::mapping::node {
namespace {

using namespace std::chrono_literals;

struct NodeTest : ::testing::Test {
  int domain = dds::test_domain_id();
  dds::Participant node_participant{dds::ParticipantOptions{}.with_name("mapping").with_domain(domain)};
  dds::Participant client{dds::ParticipantOptions{}.with_name("client").with_domain(domain)};
  dds::Writer<msg::RangeImage> images = client.writer(dds::topics::kRangeImage);
  dds::Reader<msg::MapDelta> deltas = client.reader(dds::topics::kMapDelta);
  dds::Reader<msg::MapSnapshot> snapshots = client.reader(dds::topics::kMapSnapshot);
  MappingCore core{map::GridSpec{}, MappingSettings{}};
  std::filesystem::path map_file = std::filesystem::temp_directory_path() / ("mapping_node_" + std::to_string(::getpid()) + ".bt");
  map::MapReplica replica;
  std::size_t deltas_seen = 0, snapshots_seen = 0;

  /// Runs the node's loop and the client's readers on this thread until `done` or the timeout.
  template <typename Done>
  bool spin(MappingNode& node, Done done, std::chrono::seconds timeout = 60s) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < deadline) {
      node.loop().spin_once(20ms);
      while (auto s = snapshots.take()) {
        ++snapshots_seen;
        EXPECT_TRUE(replica.on_snapshot(std::span<const std::uint8_t>(s->payload().data(), s->payload().size())));
      }
      while (auto d = deltas.take()) {
        ++deltas_seen;
        // Each delta is one scan's: one version step, and the scan changed voxels.
        EXPECT_EQ(d->new_version(), d->base_version() + 1);
        EXPECT_GT(d->change_count(), 0u);
        auto r = replica.on_delta(std::span<const std::uint8_t>(d->payload().data(), d->payload().size()));
        EXPECT_TRUE(r) << (r ? "" : r.error().describe());
      }
      if (done()) return true;
    }
    return false;
  }

  msg::RangeImage image(int k, int n) {
    static const sensor_model::SensorSpec spec;
    static const sensor_model::RayTable rays(spec);
    auto img = map::test::render(map::test::object_and_backdrop(), rays, map::test::orbit_pose(k, n), static_cast<std::uint64_t>(k + 1),
                                 90u + static_cast<unsigned>(k));
    auto m = dds::to_msg(img, "test");
    EXPECT_TRUE(m) << (m ? "" : m.error().describe());
    return *m;
  }

  void TearDown() override { std::filesystem::remove(map_file); }
};

TEST_F(NodeTest, ReplicaFromSnapshotsAndDeltasEqualsTheNodesMap) {
  core.set_initial_version(1000);
  NodeSettings settings;
  settings.run_id = "test";
  settings.final_map = map_file;
  MappingNode node(node_participant, core, settings);
  ASSERT_TRUE(images.wait_for_matched(1, 10s));
  ASSERT_TRUE(deltas.wait_for_matched(1, 10s));
  ASSERT_TRUE(node.wait_for_subscribers(1, 10s));
  ASSERT_TRUE(snapshots.wait_for_matched(1, 10s));
  node.publish_snapshot();
  ASSERT_TRUE(spin(node, [&] { return snapshots_seen >= 1; }));
  EXPECT_EQ(replica.version(), 1000u);

  for (int k = 0; k < 3; ++k) ASSERT_TRUE(images.write(image(k, 3)));
  ASSERT_TRUE(spin(node, [&] { return deltas_seen >= 3; })) << "deltas seen: " << deltas_seen;
  EXPECT_EQ(node.scans_integrated(), 3u);
  EXPECT_EQ(replica.version(), 1003u);
  EXPECT_FALSE(replica.needs_snapshot());
  EXPECT_TRUE(replica.map().same_states(core.map().occupancy()));

  // A scan from far outside the workspace: rejected by the core, no delta, map unchanged.
  auto far = image(0, 1);
  far.header().scan_sequence(50);
  far.T_world_sensor().position().x(20.0);
  ASSERT_TRUE(images.write(far));
  spin(node, [] { return false; }, 3s);
  EXPECT_EQ(deltas_seen, 3u);
  EXPECT_EQ(core.version(), 1003u);
  EXPECT_EQ(core.rejected_count(), 1u);

  node.shutdown();
  ASSERT_TRUE(std::filesystem::exists(map_file));
  auto back = map::read_octomap(map_file);
  ASSERT_TRUE(back);
  EXPECT_EQ(back->occupancy().count_differences(core.map().occupancy()), 0u);
}

TEST_F(NodeTest, IntegratesAtTheRegisteredPoseWhenConfigured) {
  MappingSettings settings;
  settings.use_registered_pose = true;
  settings.registered_pose_timeout_s = 60.0;
  MappingCore registered_core(map::GridSpec{}, settings);
  registered_core.set_initial_version(2000);
  MappingNode node(node_participant, registered_core, NodeSettings{});
  dds::Writer<msg::RegisteredScan> registrations = client.writer(dds::topics::kRegisteredScan);
  ASSERT_TRUE(images.wait_for_matched(1, 10s));
  ASSERT_TRUE(registrations.wait_for_matched(1, 10s));
  ASSERT_TRUE(deltas.wait_for_matched(1, 10s));
  ASSERT_TRUE(node.wait_for_subscribers(1, 10s));

  // The arm reports a pose 5 cm off; registration corrects it to the true one.
  auto m = image(0, 1);
  auto truth = dds::to_pose(m.T_world_sensor());
  ASSERT_TRUE(truth);
  m.T_world_sensor().position().x(m.T_world_sensor().position().x() + 0.05);
  ASSERT_TRUE(images.write(m));
  spin(node, [] { return false; }, 2s);
  EXPECT_EQ(deltas_seen, 0u);  // waits for the registration result

  msg::RegisteredScan reg;
  reg.header(dds::make_header("test", m.header().scan_sequence(), "world"));
  reg.status(msg::kRegistrationOk);
  reg.T_world_sensor(dds::to_msg(*truth));
  reg.fitness_rmse_m(0.002);
  reg.inlier_fraction(0.9);
  ASSERT_TRUE(registrations.write(reg));
  ASSERT_TRUE(spin(node, [&] { return deltas_seen >= 1; }));
  EXPECT_EQ(registered_core.version(), 2001u);

  // The same scan integrated locally at the true pose gives the same map.
  MappingCore local(map::GridSpec{}, MappingSettings{});
  auto img = dds::to_range_image(m);
  ASSERT_TRUE(img);
  ASSERT_TRUE(local.integrate(*img, *truth));
  EXPECT_TRUE(local.map().occupancy().same_states(registered_core.map().occupancy()));
}

}  // namespace
}  // namespace vantage::mapping::node
