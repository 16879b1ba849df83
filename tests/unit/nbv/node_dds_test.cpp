// The nbv node over real DDS participants in one process (label dds): versioned answers, a bounded
// wait for a version not yet held, no stale answers, and a full answer once map, model and scan
// are in.
#include <gtest/gtest.h>

#include <atomic>
#include <fstream>
#include <limits>
#include <thread>
#include <unistd.h>

#include "box_scene.hpp"
#include "nbv_node.hpp"
#include "support/wait.hpp"
#include "vantage/dds/convert.hpp"
#include "vantage/dds/domain.hpp"
#include "vantage/map/occupancy_map.hpp"

namespace vantage::nbv_node {
namespace {

using namespace std::chrono_literals;

struct NodeTest : ::testing::Test {
  int domain = dds::test_domain_id();
  scene::SceneSetup setup = scene::load_scene_setup(std::string(VANTAGE_SOURCE_DIR) + "/config/scenes/bunny.yaml");
  std::unique_ptr<dds::Participant> node_participant;
  std::unique_ptr<NbvNode> node;
  std::thread thread;
  dds::Participant client{dds::ParticipantOptions{}.with_name("client").with_domain(domain)};
  dds::Writer<msg::ViewPlanRequest> requests = client.writer(dds::topics::kViewPlanRequest);
  dds::Reader<msg::ViewCandidates> answers = client.reader(dds::topics::kViewCandidates);
  std::uint64_t next_id = 1;

  void SetUp() override {
    dds::clear_stop();
    node_participant = std::make_unique<dds::Participant>(dds::ParticipantOptions{}.with_name("nbv").with_domain(domain));
    NodeSettings settings;
    settings.planner.space.position_theta_cells = settings.planner.space.position_phi_cells = 16;
    settings.planner.space.orientation_theta_cells = settings.planner.space.orientation_phi_cells = 16;
    node = std::make_unique<NbvNode>(*node_participant, setup, settings);
    thread = std::thread([this] { node->run(); });
    ASSERT_TRUE(requests.wait_for_matched(1, 10s));
    ASSERT_TRUE(answers.wait_for_matched(1, 10s));
    ASSERT_TRUE(node->wait_for_subscribers(1, 10s));
  }
  void TearDown() override {
    dds::request_stop();
    thread.join();
    dds::clear_stop();
  }
  msg::ViewCandidates ask(std::uint64_t map_version, std::uint64_t model_version, double budget_s = 0.3) {
    msg::ViewPlanRequest r;
    r.header(dds::make_header("test", 1, "world"));
    r.request_id(next_id++);
    r.map_version(map_version);
    r.model_version(model_version);
    r.method(msg::kMethodPaper);
    r.top_k(5);
    r.time_budget_s(budget_s);
    EXPECT_TRUE(requests.write(r).has_value());
    for (auto deadline = std::chrono::steady_clock::now() + 20s; std::chrono::steady_clock::now() < deadline;) {
      auto a = answers.wait_take(1s);
      if (a && a->request_id() == r.request_id()) return *a;
    }
    ADD_FAILURE() << "no answer to request " << r.request_id();
    return {};
  }
};

// A flood of 200 requests (unique ids) for a map version that never comes: 32 wait (the bound,
// docs/bounds.md), the other 168 are refused at once with a reason and counted in the status.
TEST_F(NodeTest, FloodOfWaitingRequestsIsRefusedBeyondTheBound) {
  dds::Reader<msg::ServiceStatus> statuses = client.reader(dds::topics::kStatus);
  std::atomic<int> refused{0};
  std::atomic<bool> done{false};
  std::thread collector([&] {
    while (!done) {
      auto a = answers.wait_take(200ms);
      if (a && a->reason().to_string().starts_with("refused: 32 requests already wait")) ++refused;
    }
  });
  constexpr int kFlood = 200;
  for (int i = 0; i < kFlood; ++i) {
    msg::ViewPlanRequest r;
    r.header(dds::make_header("test", 1, "world"));
    r.request_id(1000 + i);
    r.map_version(1000);
    r.method(msg::kMethodPaper);
    r.top_k(5);
    r.time_budget_s(8.0);
    ASSERT_TRUE(requests.write(r).has_value());
    // In batches of 16 (the command role's reader history), each taken by the node before the
    // next: else the history replaces requests before they are seen (a DDS bound, not this one).
    if (i % 16 == 15) {
      ASSERT_TRUE(requests.wait_for_acknowledgments(10s));
      const int expected = std::max(0, i + 1 - 32);
      EXPECT_TRUE(test::wait_until([&] { return node->requests_taken() == static_cast<std::uint64_t>(i + 1); }, 10s))
          << node->requests_taken() << " of " << i + 1 << " requests taken";
      EXPECT_TRUE(test::wait_until([&] { return refused >= expected; }, 10s)) << refused << " of " << expected;
    }
  }
  ASSERT_TRUE(requests.wait_for_acknowledgments(10s));
  std::uint64_t rejected = 0;
  for (auto deadline = std::chrono::steady_clock::now() + 10s; std::chrono::steady_clock::now() < deadline && rejected < 168;) {
    if (auto st = statuses.wait_take(200ms); st && st->service().to_string() == "nbv") rejected = st->rejected_count();
  }
  test::wait_until([&] { return refused >= 168; }, 5s);
  done = true;
  collector.join();
  EXPECT_EQ(rejected, 168u);
  EXPECT_EQ(refused.load(), 168);
}

TEST_F(NodeTest, AnswersOnlyForTheVersionsItHolds) {
  // a map version the node does not have: bounded wait, then a status and a reason
  const auto t0 = std::chrono::steady_clock::now();
  auto a = ask(3, 0, 0.3);
  EXPECT_EQ(a.status(), msg::kViewPlanVersionUnavailable);
  EXPECT_NE(a.reason().to_string().find("map version 3"), std::string::npos) << a.reason().to_string();
  EXPECT_LT(std::chrono::steady_clock::now() - t0, 10s);
  EXPECT_TRUE(a.candidates().empty());
  // the versions it has (none yet): no targets, so nothing to plan
  a = ask(0, 0);
  EXPECT_EQ(a.status(), msg::kViewPlanNoTargets) << a.reason().to_string();

  // feed a map snapshot (v2), a scan with its registration (model v1) and the model update
  dds::Writer<msg::MapSnapshot> snapshots = client.writer(dds::topics::kMapSnapshot);
  dds::Writer<msg::RangeImage> images = client.writer(dds::topics::kRangeImage);
  dds::Writer<msg::RegisteredScan> registered = client.writer(dds::topics::kRegisteredScan);
  dds::Writer<msg::ModelUpdate> models = client.writer(dds::topics::kModelUpdate);
  ASSERT_TRUE(snapshots.wait_for_matched(1, 10s) && images.wait_for_matched(1, 10s) &&
              registered.wait_for_matched(1, 10s) && models.wait_for_matched(1, 10s));

  map::GridSpec grid;
  grid.origin_m = setup.workspace.origin_m;
  grid.voxel_m = setup.workspace.voxel_m;
  grid.dims = setup.workspace.dims();
  map::OccupancyMap m(grid);
  m.set_version(2);
  msg::MapSnapshot snap;
  snap.header(dds::make_header("test", 1, "world"));
  snap.version(2);
  snap.grid().origin_m().x(grid.origin_m.x());
  snap.grid().origin_m().y(grid.origin_m.y());
  snap.grid().origin_m().z(grid.origin_m.z());
  snap.grid().voxel_m(grid.voxel_m);
  snap.grid().dims({static_cast<std::uint32_t>(grid.dims.x()), static_cast<std::uint32_t>(grid.dims.y()),
                    static_cast<std::uint32_t>(grid.dims.z())});
  snap.encoding(msg::kMapEncodingVmd1);
  snap.payload(m.encode_snapshot());
  ASSERT_TRUE(snapshots.write(snap).has_value());

  // the box scene moved under the ROI: a 0.2 m box on a floor
  const sensor_model::RayTable rays(setup.sensor.spec);
  const Eigen::Vector3d shift = setup.roi.center_m - Eigen::Vector3d(0, 0, 0.1);
  auto img = nbv::testing::scan(Eigen::Vector3d(-0.5, 0.05, 0.45), rays, 1);
  img.T_world_sensor.pretranslate(shift);
  auto img_msg = dds::to_msg(img, "test", "sensor");
  ASSERT_TRUE(img_msg.has_value()) << img_msg.error().message;
  ASSERT_TRUE(images.write(*img_msg).has_value());
  msg::RegisteredScan reg;
  reg.header(dds::make_header("test", 1, "world"));
  reg.status(msg::kRegistrationFirstScan);
  reg.T_world_sensor(dds::to_msg(img.T_world_sensor));
  reg.model_version(1);
  ASSERT_TRUE(registered.write(reg).has_value());
  msg::ModelUpdate mu;
  mu.header(dds::make_header("test", 1, "world"));
  mu.base_model_version(0);
  mu.model_version(1);
  std::uint32_t id = 0;
  for (const auto& p : sensor_model::to_points(img, rays)) {
    msg::ModelPoint mp;
    mp.id(id++);
    mp.position_m({p.point.x(), p.point.y(), p.point.z()});
    mp.normal({0.0f, 0.0f, 0.0f});
    mu.points().push_back(mp);
  }
  ASSERT_TRUE(models.write(mu).has_value());

  // asked before everything arrived, the node waits within the budget and answers for exactly v2/v1
  a = ask(2, 1, 8.0);
  ASSERT_EQ(a.status(), msg::kViewPlanOk) << a.reason().to_string();
  EXPECT_EQ(a.map_version(), 2U);
  EXPECT_EQ(a.model_version(), 1U);
  EXPECT_GT(a.target_count(), 20U);
  ASSERT_FALSE(a.candidates().empty());
  EXPECT_LE(a.candidates().size(), 5U);
  EXPECT_TRUE(a.candidates()[0].roll_free());
  EXPECT_GT(a.candidates()[0].target_count(), 0U);
  // an older version is never answered from newer state
  a = ask(1, 1);
  EXPECT_EQ(a.status(), msg::kViewPlanVersionUnavailable);
  EXPECT_NE(a.reason().to_string().find("superseded"), std::string::npos) << a.reason().to_string();
}

}  // namespace
}  // namespace vantage::nbv_node

namespace vantage::nbv_node {
namespace {

TEST_F(NodeTest, ABadTargetGetsAStatusAndAReason) {
  msg::ViewPlanRequest r;
  r.header(dds::make_header("test", 1, "world"));
  r.request_id(77);
  r.method(msg::kMethodPaper);
  r.top_k(5);
  r.time_budget_s(1.0);
  msg::ViewTarget t;
  t.position_m().x(std::numeric_limits<double>::quiet_NaN());
  t.normal().z(1.0);
  r.targets({t});
  ASSERT_TRUE(requests.write(r).has_value());
  for (auto deadline = std::chrono::steady_clock::now() + 20s; std::chrono::steady_clock::now() < deadline;) {
    auto a = answers.wait_take(1s);
    if (a && a->request_id() == 77) {
      EXPECT_EQ(a->status(), msg::kViewPlanBadRequest);
      EXPECT_NE(a->reason().to_string().find("target 0: non-finite position"), std::string::npos) << a->reason().to_string();
      EXPECT_TRUE(a->candidates().empty());
      return;
    }
  }
  ADD_FAILURE() << "no answer to a request with a non-finite target";
}

TEST(NbvSettings, ShippedFileLoadsAndTyposAreErrors) {
  const auto s = load_settings(std::string(VANTAGE_SOURCE_DIR) + "/services/nbv/nbv.yaml");
  EXPECT_EQ(s.planner.space.radii_m.size(), 4U);
  EXPECT_EQ(s.planner.space.orientation_phi_cells, 32);
  EXPECT_EQ(s.planner.method, nbv::Method::kPaper);
  EXPECT_EQ(s.targets.silhouette_targets, nbv::TargetSettings{}.silhouette_targets);
  EXPECT_EQ(s.targets.silhouette_gap_px, nbv::TargetSettings{}.silhouette_gap_px);
  const auto dir = std::filesystem::temp_directory_path() / ("nbv_settings_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "bad.yaml") << "search: {unknown_block: true}\n";
  EXPECT_THROW(load_settings(dir / "bad.yaml"), ConfigError);
  std::ofstream(dir / "bad2.yaml") << "viewpoint_space: {radii_m: [0.3, -1]}\n";
  EXPECT_THROW(load_settings(dir / "bad2.yaml"), ConfigError);
  std::ofstream(dir / "bad3.yaml") << "targets: {silhouette_gap_px: 40}\n";
  try {
    load_settings(dir / "bad3.yaml");
    ADD_FAILURE() << "a silhouette gap of 40 px was accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("bad3.yaml"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("silhouette_gap_px"), std::string::npos) << e.what();
  }
  // The old name of the paper's method is refused, with the file, the key and the accepted names.
  std::ofstream(dir / "old_method.yaml") << "method: target_cones\n";
  try {
    load_settings(dir / "old_method.yaml");
    ADD_FAILURE() << "method: target_cones was accepted";
  } catch (const ConfigError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("old_method.yaml"), std::string::npos) << what;
    EXPECT_NE(what.find("method"), std::string::npos) << what;
    EXPECT_NE(what.find("unknown view method 'target_cones' (accepted: paper, volumetric, random)"), std::string::npos) << what;
  }
  std::ofstream(dir / "volumetric.yaml") << "method: volumetric\n";
  EXPECT_EQ(load_settings(dir / "volumetric.yaml").planner.method, nbv::Method::kVolumetric);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace vantage::nbv_node
