#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <cstring>
#include <fstream>

#include "synthetic_scan.hpp"
#include "vantage/config/yaml.hpp"
#include "vantage/map/map_replica.hpp"
#include "vantage/map/octomap_io.hpp"
#include "vantage/mapping/mapping_core.hpp"

using namespace vantage;
using namespace vantage::mapping;

namespace {

/// A stand-in robot: one sphere whose centre is joint 0's value along x (kinematics lives in the node).
void fake_robot(const kinematics::Joints& q, std::vector<map::Sphere>& out) {
  out.push_back({Eigen::Vector3d(q[0], -1.0, 0.3), 0.1});
}

sensor_model::RangeImage scan(int k, int n) {
  static const sensor_model::SensorSpec spec;
  static const sensor_model::RayTable rays(spec);
  static const auto scene = map::test::object_and_backdrop();
  auto img = map::test::render(scene, rays, map::test::orbit_pose(k, n), static_cast<std::uint64_t>(k + 1), 70u + static_cast<unsigned>(k));
  img.joints_rad = Joints::Zero();
  return img;
}

}  // namespace

TEST(MappingCore, SeedThenScansProduceChainedDeltasAReplicaFollows) {
  MappingSettings s;
  s.snapshot_every_scans = 2;
  s.snapshot_period_s = 0;
  MappingCore core(map::GridSpec{}, s, fake_robot);
  map::MapReplica replica;
  auto seed = core.seed_free({0.2, 0, 0, 0, 0, 0});
  ASSERT_TRUE(seed) << seed.error().describe();
  EXPECT_TRUE(core.seeded());
  EXPECT_EQ(core.map().occupancy().at({0.2, -1.0, 0.3}), map::Occupancy::kFree);
  ASSERT_TRUE(replica.on_delta(seed->encoded));
  EXPECT_FALSE(core.snapshot_due(0.0));
  for (int k = 0; k < 3; ++k) {
    auto r = core.integrate(scan(k, 3));
    ASSERT_TRUE(r) << r.error().describe();
    EXPECT_EQ(r->base_version + 1, r->new_version);
    EXPECT_EQ(r->sequence, static_cast<std::uint64_t>(k + 1));
    auto out = replica.on_delta(r->encoded);
    ASSERT_TRUE(out);
    EXPECT_EQ(*out, map::MapReplica::Outcome::kApplied);
    if (k == 0) {
      EXPECT_TRUE(core.snapshot_due(1.0));  // seed + one scan = 2 updates
      const auto snap = core.snapshot();
      core.mark_snapshot_published(1.0);
      map::MapReplica late;
      ASSERT_TRUE(late.on_snapshot(snap));
      EXPECT_TRUE(late.map().same_states(core.map().occupancy()));
      EXPECT_FALSE(core.snapshot_due(1.0));
    }
  }
  EXPECT_TRUE(replica.map().same_states(core.map().occupancy()));
  EXPECT_EQ(core.integrate_timing().count, 3u);
  EXPECT_GT(core.integrate_timing().mean_s(), 0.0);
}

TEST(MappingCore, DuplicatesAndBadScansAreRejectedAndCounted) {
  MappingCore core(map::GridSpec{}, MappingSettings{}, fake_robot);
  const auto img = scan(0, 1);
  ASSERT_TRUE(core.integrate(img));
  const auto v = core.version();
  auto dup = core.integrate(img);
  ASSERT_FALSE(dup);
  auto bad = scan(0, 1);
  bad.sequence = 9;
  bad.ranges_m.resize(10);
  EXPECT_FALSE(core.integrate(bad));
  bad = scan(0, 1);
  bad.sequence = 10;
  bad.joints_rad[2] = NAN;
  EXPECT_FALSE(core.integrate(bad));
  bad.joints_rad[2] = 0;
  geometry::Pose nan_pose = bad.T_world_sensor;
  nan_pose.translation().z() = NAN;
  EXPECT_FALSE(core.integrate(bad, nan_pose));
  EXPECT_EQ(core.version(), v);
  EXPECT_EQ(core.rejected_count(), 4u);
}

TEST(MappingCore, SelfFilterUsesTheRobotSpheresWithPadding) {
  // The robot "sphere" placed on the object: its returns are not obstacles.
  auto robot = [](const kinematics::Joints&, std::vector<map::Sphere>& out) { out.push_back({Eigen::Vector3d(0, 0, 0.6), 0.15}); };
  MappingSettings s;
  s.self_filter_padding_m = 0.02;
  MappingCore core(map::GridSpec{}, s, robot);
  auto r = core.integrate(scan(0, 1));
  ASSERT_TRUE(r);
  EXPECT_GT(r->stats.rays_self, 5000u);
  EXPECT_EQ(core.map().occupancy().sphere({Eigen::Vector3d(0, 0, 0.6), 0.15}), map::VolumeStatus::kUnknown);
}

// The robot's fixed base (not in the arm's cover) filters the same way: without it its returns
// are obstacles.
TEST(MappingCore, FixedRobotSpheresFilterTheirReturnsToo) {
  const map::Sphere base{Eigen::Vector3d(0, 0, 0.6), 0.15};
  MappingCore without(map::GridSpec{}, MappingSettings{}, fake_robot);
  ASSERT_TRUE(without.integrate(scan(0, 1)));
  EXPECT_EQ(without.map().occupancy().sphere(base), map::VolumeStatus::kOccupied);
  MappingCore with(map::GridSpec{}, MappingSettings{}, fake_robot);
  with.set_fixed_robot_spheres({base});
  auto r = with.integrate(scan(0, 1));
  ASSERT_TRUE(r);
  EXPECT_GT(r->stats.rays_self, 5000u);
  EXPECT_EQ(with.map().occupancy().sphere(base), map::VolumeStatus::kUnknown);
}

TEST(MappingCore, CorrectedPoseIsUsedWhenGiven) {
  MappingCore a(map::GridSpec{}, MappingSettings{}), b(map::GridSpec{}, MappingSettings{});
  auto img = scan(0, 1);
  const geometry::Pose truth = img.T_world_sensor;
  auto measured = img;
  measured.T_world_sensor.translation().x() += 0.05;  // what the arm reported
  auto ra = a.integrate(measured, truth);
  auto rb = b.integrate(img);
  ASSERT_TRUE(ra && rb);
  EXPECT_TRUE(ra->pose_corrected);
  EXPECT_TRUE(a.map().occupancy().same_states(b.map().occupancy()));
}

TEST(MappingCore, WritesTheFinalMap) {
  MappingCore core(map::GridSpec{}, MappingSettings{});
  ASSERT_TRUE(core.integrate(scan(0, 1)));
  const auto file = std::filesystem::temp_directory_path() / ("mapping_core_" + std::to_string(::getpid()) + ".bt");
  ASSERT_TRUE(core.write_map(file));
  auto back = map::read_octomap(file);
  ASSERT_TRUE(back);
  EXPECT_EQ(back->occupancy().count_differences(core.map().occupancy()), 0u);
  std::filesystem::remove(file);
}

TEST(MappingSettings, ReadsYamlAndRejectsBadValues) {
  const auto node = config::Node::parse("max_range_m: 2.5\nthreads: 1\nuse_registered_pose: true\nsnapshot_every_scans: 3\nfinal_map: /tmp/x.bt\n");
  const auto s = MappingSettings::from_yaml(node);
  EXPECT_DOUBLE_EQ(s.integrator.max_range_m, 2.5);
  EXPECT_EQ(s.integrator.threads, 1);
  EXPECT_TRUE(s.use_registered_pose);
  EXPECT_EQ(s.snapshot_every_scans, 3);
  EXPECT_EQ(s.final_map, "/tmp/x.bt");
  EXPECT_THROW(MappingSettings::from_yaml(config::Node::parse("threads: 3\n")), ConfigError);
  EXPECT_THROW(MappingSettings::from_yaml(config::Node::parse("max_rnage_m: 2\n")), ConfigError);
  EXPECT_THROW(MappingSettings::from_yaml(config::Node::parse("final_map: /tmp/x.txt\n")), ConfigError);
  EXPECT_THROW(MappingSettings::from_yaml(config::Node::parse("prob_hit: 0.3\n")), ConfigError);
}

TEST(PoseSync, WaitsForTheCorrectionOrTheTimeout) {
  PoseSync sync(true, 2.0);
  auto a = scan(0, 2), b = scan(1, 2);
  sync.add_image(a, 0.0);
  sync.add_image(b, 0.5);
  EXPECT_TRUE(sync.pop_ready(1.0).empty());
  geometry::Pose corr = a.T_world_sensor;
  corr.translation().x() += 0.01;
  sync.add_correction(b.sequence, std::nullopt, 1.1);  // b's registration failed: measured pose
  sync.add_correction(a.sequence, corr, 1.2);
  auto ready = sync.pop_ready(1.3);
  ASSERT_EQ(ready.size(), 2u);
  EXPECT_EQ(ready[0].image.sequence, a.sequence);
  ASSERT_TRUE(ready[0].corrected);
  EXPECT_TRUE(ready[0].corrected->isApprox(corr));
  EXPECT_FALSE(ready[1].corrected);
  EXPECT_FALSE(ready[1].timed_out);
  sync.add_image(scan(0, 2), 5.0);
  EXPECT_TRUE(sync.pop_ready(6.0).empty());
  ready = sync.pop_ready(7.5);
  ASSERT_EQ(ready.size(), 1u);
  EXPECT_TRUE(ready[0].timed_out);
  PoseSync direct(false, 2.0);
  direct.add_image(scan(0, 1), 0.0);
  EXPECT_EQ(direct.pop_ready(0.0).size(), 1u);
}

// ---- the journal: a mapping process started again has the map it had -----------------------------

namespace {

std::filesystem::path journal_path(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() / ("vantage_journal_test_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  return dir / (name + ".journal");
}

// A core as the service makes one: its initial version, then the seed.
MappingCore seeded_core(std::uint64_t initial_version) {
  MappingCore core(map::GridSpec{}, MappingSettings{}, fake_robot);
  core.set_initial_version(initial_version);
  EXPECT_TRUE(core.seed_free({0.2, 0, 0, 0, 0, 0}));
  return core;
}

}  // namespace

TEST(ScanJournal, ARestartAfter30ScansHasTheMapVoxelForVoxel) {
  constexpr std::uint64_t kInitial = 7ull << 20;
  constexpr int kScans = 30;
  const auto file = journal_path("thirty");
  MappingCore before = seeded_core(kInitial);
  auto journal = ScanJournal::create(file, kInitial);
  ASSERT_TRUE(journal) << journal.error().describe();
  for (int k = 0; k < kScans; ++k) {
    const auto image = scan(k, kScans);
    // Every third scan at registration's corrected pose, as the node integrates them.
    std::optional<geometry::Pose> corrected;
    if (k % 3 == 1) corrected = Eigen::Translation3d(0.002, -0.001, 0.0) * image.T_world_sensor;
    ASSERT_TRUE(before.integrate(image, corrected));
    ASSERT_TRUE(journal->append(image, corrected));
  }
  EXPECT_EQ(journal->scans(), static_cast<std::uint64_t>(kScans));

  const auto contents = ScanJournal::read(file);
  ASSERT_TRUE(contents) << contents.error().describe();
  EXPECT_EQ(contents->initial_version, kInitial);
  EXPECT_EQ(contents->scans.size(), static_cast<std::size_t>(kScans));
  EXPECT_EQ(contents->torn_bytes, 0u);
  MappingCore after = seeded_core(contents->initial_version);
  const auto replayed = after.replay(*contents);
  ASSERT_TRUE(replayed) << replayed.error().describe();
  EXPECT_EQ(*replayed, static_cast<std::size_t>(kScans));
  EXPECT_EQ(after.version(), before.version());
  const auto a = before.map().log_odds(), b = after.map().log_odds();
  ASSERT_EQ(a.size(), b.size());
  std::size_t differing = 0, observed = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    differing += a[i] != b[i];
    observed += a[i] != map::ProbabilisticMap::kUnknownLogOdds;
  }
  EXPECT_EQ(differing, 0u) << "of " << a.size() << " voxels";
  EXPECT_GT(observed, 10000u);  // the scans saw something: the comparison is not of two empty maps
  // And they go on alike: the next scan makes the same delta in both, byte for byte; the scan taken
  // again after a restart (the journal's last sequence) is integrated, not refused as a duplicate.
  const auto again = scan(kScans - 1, kScans);
  const auto da = before.integrate(scan(kScans, kScans + 1)), db = after.integrate(scan(kScans, kScans + 1));
  ASSERT_TRUE(da && db);
  EXPECT_EQ(da->encoded, db->encoded);
  MappingCore retaken = seeded_core(kInitial);
  ASSERT_TRUE(retaken.replay(*contents));
  EXPECT_TRUE(retaken.integrate(again)) << "the retaken scan was refused";
  std::filesystem::remove_all(file.parent_path());
}

TEST(ScanJournal, ATornLastRecordIsDroppedAndCutBeforeAppending) {
  const auto file = journal_path("torn");
  {
    auto journal = ScanJournal::create(file, 1);
    ASSERT_TRUE(journal);
    for (int k = 0; k < 3; ++k) ASSERT_TRUE(journal->append(scan(k, 3), std::nullopt));
  }
  const auto whole = std::filesystem::file_size(file);
  std::filesystem::resize_file(file, whole - 100);  // a kill -9 in the middle of the third write
  auto torn = ScanJournal::read(file);
  ASSERT_TRUE(torn);
  EXPECT_EQ(torn->scans.size(), 2u);
  EXPECT_GT(torn->torn_bytes, 0u);
  {
    auto journal = ScanJournal::append_to(file, *torn);
    ASSERT_TRUE(journal) << journal.error().describe();
    ASSERT_TRUE(journal->append(scan(2, 3), std::nullopt));
  }
  const auto mended = ScanJournal::read(file);
  ASSERT_TRUE(mended);
  EXPECT_EQ(mended->scans.size(), 3u);
  EXPECT_EQ(mended->torn_bytes, 0u);
  EXPECT_EQ(std::filesystem::file_size(file), whole);
  const auto& read_back = mended->scans[2].image.ranges_m;
  const auto original = scan(2, 3).ranges_m;  // NaN != NaN: compare the bytes
  ASSERT_EQ(read_back.size(), original.size());
  EXPECT_EQ(std::memcmp(read_back.data(), original.data(), original.size() * sizeof(float)), 0);
  std::filesystem::remove_all(file.parent_path());
}

TEST(ScanJournal, AFileThatIsNoJournalIsRefusedByName) {
  const auto file = journal_path("foreign");
  { std::ofstream(file) << "solid cube\n"; }
  const auto r = ScanJournal::read(file);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, ErrorCode::kInvalidArgument);
  EXPECT_NE(r.error().message.find(file.string()), std::string::npos) << r.error().message;
  EXPECT_NE(r.error().message.find("not a scan journal"), std::string::npos) << r.error().message;
  std::filesystem::remove_all(file.parent_path());
}
