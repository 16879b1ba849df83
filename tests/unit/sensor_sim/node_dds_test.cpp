// The sensor node over real DDS, in one process on a test domain: a scan request gets one range
// image cast from the TRUE joints, stamped with the REPORTED joints and their forward kinematics,
// carrying the request's id and sequence; malformed requests and impossible joint states are
// dropped; a request without any joint state expires.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <thread>

#include "sensor_sim_node.hpp"
#include "support/wait.hpp"
#include "vantage/dds/convert.hpp"
#include "vantage/dds/domain.hpp"
#include "vantage/robot/robot.hpp"
#include "vantage/scene/scene.hpp"

namespace vantage::sensor_sim::node {
namespace {

using namespace std::chrono_literals;
const std::filesystem::path kScenes = std::filesystem::path(VANTAGE_SOURCE_DIR) / "config/scenes";

struct Harness {
  scene::Scene scene = scene::load_scene(kScenes / "bunny.yaml");
  kinematics::ArmModel arm = robot::make_arm(scene.setup.robot, scene.setup.file);
  SimulatedSensor sim{scene, arm, [] {
                        NoiseSettings n;
                        n.enabled = false;
                        return n;
                      }()};
  dds::Participant node_participant{dds::ParticipantOptions().with_name("sensor").with_domain(dds::test_domain_id())};
  dds::Participant peer{dds::ParticipantOptions().with_name("peer").with_domain(dds::test_domain_id())};
  dds::Writer<msg::ScanRequest> requests = peer.writer(dds::topics::kScanRequest);
  dds::Writer<msg::JointState> reported = peer.writer(dds::topics::kJointState);
  dds::Writer<msg::JointState> truth = peer.writer(dds::topics::kTrueJointState);
  dds::Reader<msg::RangeImage> images = peer.reader(dds::topics::kRangeImage);
  std::unique_ptr<SensorSimNode> node;
  std::atomic<bool> stop{false};
  std::thread spinner;

  explicit Harness(NodeSettings settings = {}) {
    node = std::make_unique<SensorSimNode>(node_participant, sim, settings);
    spinner = std::thread([this] {
      while (!stop) node->loop().spin_once(10ms);
    });
    EXPECT_TRUE(requests.wait_for_matched(1, 5s));
    EXPECT_TRUE(images.wait_for_matched(1, 5s));
    EXPECT_TRUE(truth.wait_for_matched(1, 5s));
    EXPECT_TRUE(reported.wait_for_matched(1, 5s));
    EXPECT_TRUE(node->wait_for_subscribers(1, 5s));
  }
  ~Harness() {
    stop = true;
    spinner.join();
  }
  // arm_sim stamps the true and the reported state of one sample alike; the node scans only with
  // such a pair.
  void send_joints(dds::Writer<msg::JointState>& w, const kinematics::Joints& q, std::uint64_t stamp_ns = 1) {
    msg::Header header = dds::make_header("r", 0, "world");
    header.stamp_ns(stamp_ns);
    ASSERT_TRUE(w.write(dds::to_msg(header, q, kinematics::Joints::Zero())));
  }
  void request(std::uint64_t sequence, std::uint64_t id) {
    msg::ScanRequest m;
    m.header(dds::make_header("run-7", sequence, "world"));
    m.request_id(id);
    ASSERT_TRUE(requests.write(m));
  }
};

TEST(SensorNode, ScanFromTruthStampedWithReported) {
  Harness h;
  const kinematics::Joints q_true = robot::initial_joints(h.scene.setup.robot);
  kinematics::Joints q_rep = q_true;
  q_rep[0] += 0.004;
  q_rep[2] -= 0.003;
  h.send_joints(h.truth, q_true);
  h.send_joints(h.reported, q_rep);
  h.request(1, 11);
  auto m = h.images.wait_take(10s);
  ASSERT_TRUE(m.has_value());
  EXPECT_EQ(m->request_id(), 11u);
  EXPECT_EQ(m->header().scan_sequence(), 1u);
  EXPECT_EQ(m->header().run_id(), "run-7");
  auto image = dds::to_range_image(*m);
  ASSERT_TRUE(image) << image.error().message;
  EXPECT_TRUE(image->T_world_sensor.isApprox(h.arm.forward(q_rep), 1e-9));
  EXPECT_EQ(image->joints_rad, q_rep);  // the message carries the doubles as they are
  // Ranges are those of a scan from the true joints.
  auto expected = h.sim.scan(q_true, q_rep, 1, 0.0);
  ASSERT_TRUE(expected);
  ASSERT_EQ(image->ranges_m.size(), expected->ranges_m.size());
  int finite = 0;
  for (std::size_t i = 0; i < expected->ranges_m.size(); ++i) {
    const float a = image->ranges_m[i], b = expected->ranges_m[i];
    ASSERT_TRUE((std::isnan(a) && std::isnan(b)) || a == b) << i;
    finite += std::isfinite(a);
  }
  EXPECT_GT(finite, 40000);
  // A repeated request id is answered once only; a new one again.
  h.request(1, 11);
  EXPECT_FALSE(h.images.wait_take(500ms).has_value());
  h.request(2, 12);
  m = h.images.wait_take(10s);
  ASSERT_TRUE(m.has_value());
  EXPECT_EQ(m->request_id(), 12u);
  // The node counts a scan after writing it: the reader may see it first on a loaded machine.
  EXPECT_TRUE(test::wait_until([&] { return h.node->scans_published() >= 2u; }, 2s));
  EXPECT_EQ(h.node->scans_published(), 2u);
}

TEST(SensorNode, RejectsMalformedRequestsAndImpossibleJoints) {
  Harness h;
  const kinematics::Joints q = robot::initial_joints(h.scene.setup.robot);
  h.send_joints(h.truth, q);
  h.send_joints(h.reported, q);
  h.request(0, 5);   // sequence 0: no scan
  h.request(3, 0);   // request id 0: no scan
  EXPECT_FALSE(h.images.wait_take(500ms).has_value());
  // A joint state far outside the limits is dropped: the last good one stays in use.
  kinematics::Joints bad = q;
  bad[1] = 10.0;
  h.send_joints(h.reported, bad);
  // The request only after the node has taken the bad state (the truth, the good one, the bad one).
  ASSERT_TRUE(test::wait_until([&] { return h.node->joint_states_taken() == 3u; }, 10s)) << h.node->joint_states_taken();
  h.request(4, 6);
  auto m = h.images.wait_take(10s);
  ASSERT_TRUE(m.has_value());
  EXPECT_DOUBLE_EQ(m->joints_rad()[1], q[1]);
}

// A true state and a reported one of different samples (a request that came between arm_sim's two
// writes) are never used together: the scan waits for the pair.
TEST(SensorNode, ScansOnlyWithATrueAndAReportedStateOfOneSample) {
  Harness h;
  const kinematics::Joints q = robot::initial_joints(h.scene.setup.robot);
  kinematics::Joints moved = q;
  moved[3] += 0.09;  // the last 25 ms of a fast wrist motion
  h.send_joints(h.truth, moved, 2);
  h.send_joints(h.reported, q, 1);
  ASSERT_TRUE(test::wait_until([&] { return h.node->joint_states_taken() == 2u; }, 10s)) << h.node->joint_states_taken();
  h.request(1, 1);
  EXPECT_FALSE(h.images.wait_take(500ms).has_value());
  h.send_joints(h.reported, moved, 2);
  auto m = h.images.wait_take(10s);
  ASSERT_TRUE(m.has_value());
  EXPECT_DOUBLE_EQ(m->joints_rad()[3], moved[3]);
}

TEST(SensorNode, RequestWithoutJointStateExpires) {
  NodeSettings settings;
  settings.state_wait_s = 0.3;
  Harness h(settings);
  h.request(1, 1);
  EXPECT_FALSE(h.images.wait_take(800ms).has_value());
  // After the expiry, a state arriving does not resurrect the old request.
  const kinematics::Joints q = robot::initial_joints(h.scene.setup.robot);
  h.send_joints(h.truth, q);
  h.send_joints(h.reported, q);
  EXPECT_FALSE(h.images.wait_take(300ms).has_value());
  h.request(2, 2);
  ASSERT_TRUE(h.images.wait_take(10s).has_value());
}

}  // namespace
}  // namespace vantage::sensor_sim::node
