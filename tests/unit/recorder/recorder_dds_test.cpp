// The recorder node over real DDS in one process (label dds): typed writers publish known messages
// on a test domain and the recording must hold exactly them, byte for byte as the generated
// PubSubType serializes them, one channel per topic, with the writers' sequence numbers; a
// TRANSIENT_LOCAL snapshot published before the recorder starts is picked up as a late joiner.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>


#include "recorder_node.hpp"
#include "serialized.hpp"
#include "support/test_images.hpp"
#include "support/write_retrying.hpp"
#include "vantage/dds/convert.hpp"
#include "vantage/dds/domain.hpp"
#include "vantage/dds/types.hpp"
#include "vantage/mcap/reader.hpp"

namespace vantage::recorder::node {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;

using vantage::test::serialized;

msg::MapSnapshot snapshot(std::uint64_t version, std::size_t bytes) {
  msg::MapSnapshot m;
  m.header(dds::make_header("test-run", version, "world"));
  m.version(version);
  m.encoding(msg::kMapEncodingVmd1);
  m.change_count(static_cast<std::uint32_t>(bytes / 4));
  std::vector<std::uint8_t> payload(bytes);
  for (std::size_t i = 0; i < bytes; ++i) payload[i] = static_cast<std::uint8_t>(i * 7 + version);
  m.payload(payload);
  return m;
}

msg::MapDelta delta(std::uint64_t base, std::size_t bytes) {
  msg::MapDelta m;
  m.header(dds::make_header("test-run", base, "world"));
  m.base_version(base);
  m.new_version(base + 1);
  m.encoding(msg::kMapEncodingVmd1);
  m.change_count(static_cast<std::uint32_t>(bytes / 4));
  std::vector<std::uint8_t> payload(bytes);
  for (std::size_t i = 0; i < bytes; ++i) payload[i] = static_cast<std::uint8_t>(i * 13 + base);
  m.payload(payload);
  return m;
}

msg::ScanRequest scan_request(std::uint64_t id) {
  msg::ScanRequest m;
  m.header(dds::make_header("test-run", id, "world"));
  m.request_id(id);
  return m;
}

struct RecorderNodeDds : ::testing::Test {
  int domain = dds::test_domain_id();
  fs::path file = fs::temp_directory_path() / ("recorder_dds_" + std::to_string(::getpid()) + ".mcap");
  dds::Participant publisher{dds::ParticipantOptions().with_name("publisher").with_domain(domain)};
  ~RecorderNodeDds() override { fs::remove(file); }

  /// Spins the node until `done` or 20 s.
  template <typename Done>
  bool spin(RecorderNode& node, Done done) {
    const auto deadline = std::chrono::steady_clock::now() + 20s;
    while (std::chrono::steady_clock::now() < deadline) {
      node.spin_once(20ms);
      if (done()) return true;
    }
    return false;
  }

  static std::uint64_t received(const RecorderNode& node, std::string_view topic) {
    for (const auto& c : node.counts()) {
      if (c.topic == topic) return c.received;
    }
    return 0;
  }
};

TEST_F(RecorderNodeDds, RecordsExactlyWhatWasPublishedByteForByteWithALateJoinedSnapshot) {
  // Before the recorder exists: two snapshots on the durable KEEP_LAST 1 topic; only the second
  // is in the writer's history for a late joiner.
  auto snapshots = publisher.writer(dds::topics::kMapSnapshot);
  const msg::MapSnapshot old_snapshot = snapshot(1, 5000), last_snapshot = snapshot(2, 300000);
  ASSERT_TRUE(snapshots.write(old_snapshot));
  ASSERT_TRUE(snapshots.write(last_snapshot));
  auto images = publisher.writer(dds::topics::kRangeImage);
  auto deltas = publisher.writer(dds::topics::kMapDelta);
  auto requests = publisher.writer(dds::topics::kScanRequest);

  auto recording = Recording::create(file);
  ASSERT_TRUE(recording) << recording.error().describe();
  std::optional<RecorderNode> node;
  node.emplace(dds::ParticipantOptions().with_domain(domain), *recording, NodeSettings{});
  for (const auto* topic : {&dds::topics::kRangeImage.name, &dds::topics::kMapDelta.name, &dds::topics::kScanRequest.name,
                            &dds::topics::kStatus.name}) {
    ASSERT_TRUE(node->wait_for_writers(*topic, 1, 10s)) << *topic;
  }
  // Matching is one-sided: the volatile writers must see the recorder's readers too.
  ASSERT_TRUE(images.wait_for_matched(1, 10s));
  ASSERT_TRUE(deltas.wait_for_matched(1, 10s));
  ASSERT_TRUE(requests.wait_for_matched(1, 10s));

  std::vector<msg::RangeImage> sent_images;
  std::vector<msg::MapDelta> sent_deltas;
  std::vector<msg::ScanRequest> sent_requests;
  for (std::uint32_t i = 1; i <= 6; ++i) {
    sent_requests.push_back(scan_request(i));
    ASSERT_TRUE(requests.write(sent_requests.back()));
    sent_images.push_back(dds::testing::pattern_image(i, i));
    ASSERT_TRUE(dds::testing::write_retrying(images, sent_images.back()));
    if (i % 2 == 0) {
      sent_deltas.push_back(delta(i, 20000 * i));
      ASSERT_TRUE(deltas.write(sent_deltas.back()));
    }
  }
  ASSERT_TRUE(spin(*node, [&] {
    return received(*node, dds::topics::kRangeImage.name) == 6 && received(*node, dds::topics::kMapDelta.name) == 3 &&
           received(*node, dds::topics::kScanRequest.name) == 6 && received(*node, dds::topics::kMapSnapshot.name) >= 1 &&
           received(*node, dds::topics::kStatus.name) >= 1;
  }));
  node->finish();
  EXPECT_EQ(node->dropped(), 0u);
  EXPECT_EQ(node->lost(), 0u);
  node.reset();
  ASSERT_TRUE(recording->close());

  auto reader = mcap::Reader::open(file);
  ASSERT_TRUE(reader) << reader.error().describe();
  // A channel for every topic of topics.hpp, typed and with its QoS role.
  std::map<std::string, std::uint16_t> channel_of;
  for (const auto& [id, c] : reader->channels()) channel_of[c.topic] = id;
  int topics = 0;
  dds::topics::for_each([&](const auto& topic) {
    using T = typename std::decay_t<decltype(topic)>::Message;
    ++topics;
    ASSERT_TRUE(channel_of.contains(std::string(topic.name))) << topic.name;
    const auto& c = reader->channels().at(channel_of.at(std::string(topic.name)));
    EXPECT_EQ(c.message_encoding, "cdr");
    EXPECT_EQ(c.metadata.at("qos_role"), topic.role);
    EXPECT_EQ(reader->schemas().at(c.schema_id).name, typename dds::TypeSupportOf<T>::PubSub().getName());
  });
  EXPECT_EQ(reader->channels().size(), static_cast<std::size_t>(topics));
  EXPECT_EQ(topics, dds::topics::kCount);

  std::map<std::string, std::vector<std::vector<std::byte>>> payloads;
  std::map<std::string, std::vector<std::uint32_t>> sequences;
  std::uint64_t last_log_time = 0;
  auto n = reader->read_messages([&](const mcap::MessageView& m) {
    const std::string& topic = reader->channels().at(m.channel_id).topic;
    payloads[topic].emplace_back(m.data.begin(), m.data.end());
    sequences[topic].push_back(m.sequence);
    EXPECT_GE(m.log_time_ns, last_log_time);
    EXPECT_GT(m.publish_time_ns, 0u);
    EXPECT_LE(m.publish_time_ns, m.log_time_ns + 1'000'000) << topic;  // one host, one clock (1 ms of slack)
    last_log_time = m.log_time_ns;
    return true;
  });
  ASSERT_TRUE(n) << n.error().describe();

  const auto expect_exactly = [&](std::string_view topic, const auto& sent) {
    const auto& got = payloads[std::string(topic)];
    ASSERT_EQ(got.size(), sent.size()) << topic;
    for (std::size_t i = 0; i < sent.size(); ++i) {
      EXPECT_EQ(got[i], serialized(sent[i])) << topic << " message " << i;
      EXPECT_EQ(sequences[std::string(topic)][i], i + 1) << topic;  // the writer's sequence numbers
    }
  };
  expect_exactly(dds::topics::kRangeImage.name, sent_images);
  expect_exactly(dds::topics::kMapDelta.name, sent_deltas);
  expect_exactly(dds::topics::kScanRequest.name, sent_requests);
  // The late joiner got the durable history: the last snapshot only, as the writer's second sample.
  ASSERT_EQ(payloads[std::string(dds::topics::kMapSnapshot.name)].size(), 1u);
  EXPECT_EQ(payloads[std::string(dds::topics::kMapSnapshot.name)][0], serialized(last_snapshot));
  EXPECT_EQ(sequences[std::string(dds::topics::kMapSnapshot.name)][0], 2u);
  // The recorder's own heartbeat is recorded too (status topic, its second participant; durable,
  // so the one published before the match arrives).
  EXPECT_GE(payloads[std::string(dds::topics::kStatus.name)].size(), 1u);
  EXPECT_EQ(payloads[std::string(dds::topics::kJointState.name)].size(), 0u);
}

TEST_F(RecorderNodeDds, RecordsOnlyTheChosenTopicsAndRefusesUnknownOnes) {
  auto recording = Recording::create(file);
  ASSERT_TRUE(recording);
  {
    NodeSettings settings;
    settings.topics = {"vantage/sensor/range_image", "vantage/map/delta"};
    RecorderNode node(dds::ParticipantOptions().with_domain(domain), *recording, settings);
    EXPECT_EQ(node.counts().size(), 2u);
  }
  NodeSettings bad;
  bad.topics = {"vantage/no/such_topic"};
  auto other = Recording::create(file.string() + ".2");
  ASSERT_TRUE(other);
  try {
    RecorderNode node(dds::ParticipantOptions().with_domain(domain), *other, bad);
    FAIL() << "an unknown topic was accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("vantage/no/such_topic"), std::string::npos) << e.what();
  }
  fs::remove(file.string() + ".2");
}

}  // namespace
}  // namespace vantage::recorder::node
