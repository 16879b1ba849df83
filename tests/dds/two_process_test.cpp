// Two separate processes exchange messages over DDS: a full 256x256 range image bit for bit
// (NaN payloads, signalling NaN, +-Inf, -0, denormals), in both directions, on the vantage.local
// and vantage.udp profiles (not vantage.shm, see docs/architecture.md); malformed samples are
// rejected where they enter, with a logged reason, while the receiving process keeps running;
// the large unbounded types go through.

#include <csignal>
#include <string>
#include <thread>

#include <gtest/gtest.h>

#include "support/child_process.hpp"
#include "support/test_images.hpp"
#include "support/wait.hpp"
#include "vantage/dds/domain.hpp"
#include "vantage/dds/participant.hpp"

namespace vantage::dds {
namespace {

using namespace std::chrono_literals;
using testing::ChildProcess;

std::vector<std::string> peer_args(const std::string& mode, const std::string& profile,
                                   std::vector<std::string> extra = {}) {
  std::vector<std::string> args{mode, "--domain", std::to_string(test_domain_id()), "--profile", profile};
  args.insert(args.end(), extra.begin(), extra.end());
  return args;
}

class TwoProcesses : public ::testing::TestWithParam<std::string> {};

TEST_P(TwoProcesses, FullRangeImagesArriveBitForBit) {
  Participant participant(ParticipantOptions().with_name("receiver").with_domain(test_domain_id()).with_profile(GetParam()));
  auto reader = participant.reader(topics::kRangeImage);
  const std::uint32_t seed = 11;
  const int count = 3;
  ChildProcess sender(VANTAGE_DDS_PEER, peer_args("send-image", GetParam(), {"--seed", std::to_string(seed),
                                                                              "--count", std::to_string(count)}));
  for (int i = 1; i <= count; ++i) {
    auto image = reader.wait_take(30s);
    ASSERT_TRUE(image.has_value()) << "image " << i << " did not arrive; sender said:\n" << sender.output();
    const auto expected = testing::pattern_image(seed + static_cast<std::uint32_t>(i), i);
    ASSERT_EQ(image->ranges_m().size(), 256u * 256u);
    EXPECT_EQ(testing::first_bit_difference(expected.ranges_m(), image->ranges_m()), -1);
    EXPECT_EQ(image->header().scan_sequence(), static_cast<std::uint64_t>(i));
    EXPECT_EQ(image->header().run_id(), expected.header().run_id());
    EXPECT_TRUE(image->T_world_sensor() == expected.T_world_sensor());
    EXPECT_EQ(image->joints_rad(), expected.joints_rad());
    EXPECT_EQ(image->width(), 256u);
    EXPECT_EQ(image->fov_rad(), expected.fov_rad());
  }
  EXPECT_EQ(sender.wait(30s), 0) << sender.output();
  EXPECT_EQ(reader.rejected_count(), 0u);
}

TEST_P(TwoProcesses, ReceiverProcessChecksEveryValue) {
  Participant participant(ParticipantOptions().with_name("sender").with_domain(test_domain_id()).with_profile(GetParam()));
  auto writer = participant.writer(topics::kRangeImage);
  const std::uint32_t seed = 23;
  const int count = 2;
  ChildProcess receiver(VANTAGE_DDS_PEER, peer_args("receive-image", GetParam(), {"--seed", std::to_string(seed),
                                                                                   "--count", std::to_string(count)}));
  ASSERT_TRUE(writer.wait_for_matched(1, 30s)) << receiver.output();
  for (int i = 1; i <= count; ++i) ASSERT_TRUE(writer.write(testing::pattern_image(seed + static_cast<std::uint32_t>(i), i)));
  EXPECT_EQ(receiver.wait(30s), 0) << receiver.output();
  EXPECT_NE(receiver.output().find("match seq=2 values=65536"), std::string::npos) << receiver.output();
}

INSTANTIATE_TEST_SUITE_P(Profiles, TwoProcesses, ::testing::Values("vantage.local", "vantage.udp"),
                         [](const auto& param_info) { return param_info.param.substr(param_info.param.find('.') + 1); });

TEST(TwoProcessesMalformed, RejectedWithReasonAndReceiverKeepsRunning) {
  Participant participant(ParticipantOptions().with_name("sender").with_domain(test_domain_id()));
  auto writer = participant.writer(topics::kRangeImage);
  ChildProcess guard(VANTAGE_DDS_PEER, peer_args("guard", "vantage.local"));
  ASSERT_TRUE(writer.wait_for_matched(1, 30s)) << guard.output();

  auto wrong_length = testing::pattern_image(1, 1);
  wrong_length.ranges_m().resize(1000);
  auto nan_pose = testing::pattern_image(2, 2);
  nan_pose.T_world_sensor().position().x(std::numeric_limits<double>::quiet_NaN());
  auto unknown_enum = testing::pattern_image(3, 3);
  unknown_enum.angular_model(static_cast<msg::AngularModel>(7));
  auto non_unit_quaternion = testing::pattern_image(4, 4);
  non_unit_quaternion.T_world_sensor().orientation().w(non_unit_quaternion.T_world_sensor().orientation().w() + 0.01);
  auto negative_range = testing::pattern_image(5, 5);
  negative_range.ranges_m()[77] = -0.5f;
  auto good = testing::pattern_image(6, 6);
  for (msg::RangeImage* m : {&wrong_length, &nan_pose, &unknown_enum, &non_unit_quaternion, &negative_range, &good}) {
    ASSERT_TRUE(writer.write(*m));
  }
  ASSERT_TRUE(guard.wait_for_output("accepted seq=6 converted=yes", 30s)) << guard.output();
  // Still running after the bad samples: it takes one more good sample.
  ASSERT_TRUE(writer.write(testing::pattern_image(7, 7)));
  ASSERT_TRUE(guard.wait_for_output("accepted seq=7 converted=yes", 30s)) << guard.output();
  guard.signal(SIGTERM);
  EXPECT_EQ(guard.wait(20s), 0) << guard.output();

  const std::string out = guard.output();
  for (int bad = 1; bad <= 5; ++bad) {
    EXPECT_EQ(out.find("accepted seq=" + std::to_string(bad) + " "), std::string::npos) << out;
  }
  EXPECT_NE(out.find("ranges_m has 1000 values, expected width x height = 256x256 = 65536"), std::string::npos) << out;
  EXPECT_NE(out.find("T_world_sensor: position = (nan"), std::string::npos) << out;
  EXPECT_NE(out.find("angular_model = 7 is not a known value"), std::string::npos) << out;
  EXPECT_NE(out.find("not a unit quaternion"), std::string::npos) << out;
  EXPECT_NE(out.find("ranges_m[77] = -0.5 is negative"), std::string::npos) << out;
  EXPECT_NE(out.find("stopped accepted=2 rejected=5"), std::string::npos) << out;
}

TEST(TwoProcessesLarge, UnboundedMapSnapshotAndModelUpdateGoThrough) {
  Participant participant(ParticipantOptions().with_name("receiver").with_domain(test_domain_id()));
  auto snapshots = participant.reader(topics::kMapSnapshot);
  auto updates = participant.reader(topics::kModelUpdate);
  const int bytes = 3 << 20;  // 3 MB: far beyond the 100-element size fastddsgen assumes
  ChildProcess sender(VANTAGE_DDS_PEER, peer_args("send-large", "vantage.local", {"--count", std::to_string(bytes)}));
  auto snapshot = snapshots.wait_take(60s);
  ASSERT_TRUE(snapshot.has_value()) << sender.output();
  ASSERT_EQ(snapshot->payload().size(), static_cast<std::size_t>(bytes));
  std::size_t wrong = 0;
  for (std::size_t i = 0; i < snapshot->payload().size(); ++i) wrong += snapshot->payload()[i] != static_cast<std::uint8_t>(i * 31 + 7);
  EXPECT_EQ(wrong, 0u);
  EXPECT_EQ(snapshot->version(), 7u);
  auto update = updates.wait_take(60s);
  ASSERT_TRUE(update.has_value()) << sender.output();
  ASSERT_EQ(update->points().size(), static_cast<std::size_t>(bytes) / 28);
  EXPECT_EQ(update->points().back().id(), update->points().size() - 1);
  EXPECT_EQ(sender.wait(30s), 0) << sender.output();
}

TEST(TwoProcessesStatus, HeartbeatAndLivelinessOfAnotherProcess) {
  Participant participant(ParticipantOptions().with_name("monitor").with_domain(test_domain_id()));
  auto reader = participant.reader(topics::kStatus);
  ChildProcess peer(VANTAGE_DDS_PEER, peer_args("status", "vantage.local"));
  std::optional<msg::ServiceStatus> ready;
  const auto start = std::chrono::steady_clock::now();
  while (!ready && std::chrono::steady_clock::now() - start < 30s) {
    auto s = reader.wait_take(1s);
    if (s && s->state() == msg::kStateReady) ready = s;
  }
  ASSERT_TRUE(ready.has_value()) << peer.output();
  EXPECT_EQ(ready->service().to_string(), "peer");
  EXPECT_EQ(ready->detail().to_string(), "peer ready");
  EXPECT_EQ(ready->map_version(), 3u);
  EXPECT_EQ(ready->model_version(), 4u);
  ASSERT_EQ(ready->stages().size(), 1u);
  EXPECT_EQ(ready->stages()[0].stage().to_string(), "work");
  auto wait_alive = [&](std::size_t n) { return test::wait_until([&] { return reader.alive_writers() == n; }, 10s); };
  EXPECT_TRUE(wait_alive(1));
  // Periodic heartbeats keep coming.
  EXPECT_TRUE(reader.wait_take(5s).has_value());
  peer.signal(SIGTERM);
  EXPECT_EQ(peer.wait(20s), 0) << peer.output();
  std::optional<msg::ServiceStatus> last;
  while (auto s = reader.wait_take(1s)) last = s;
  ASSERT_TRUE(last.has_value());
  EXPECT_EQ(last->state(), msg::kStateStopping);
  EXPECT_TRUE(wait_alive(0));
}

}  // namespace
}  // namespace vantage::dds
