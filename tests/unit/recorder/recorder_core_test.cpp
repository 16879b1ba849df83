// The recorder's core without DDS: the bounded queue (order, log times, drops at its bounds) and a
// Recording read back with the MCAP reader (schemas, channels, metadata, attachments, messages).
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <thread>

#include "vantage/idl/schemas.hpp"
#include "vantage/mcap/reader.hpp"
#include "vantage/recorder/message_queue.hpp"
#include "vantage/recorder/recording.hpp"

namespace vantage::recorder {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;

RecordedMessage message(std::uint16_t channel, std::uint32_t sequence, std::size_t size) {
  RecordedMessage m;
  m.channel = channel;
  m.sequence = sequence;
  m.publish_time_ns = 1000 + sequence;
  m.data.resize(size);
  for (std::size_t i = 0; i < size; ++i) m.data[i] = static_cast<std::uint8_t>(i * 31 + sequence);
  return m;
}

fs::path temp_file(const std::string& name) {
  return fs::temp_directory_path() / ("recorder_core_" + std::to_string(::getpid()) + "_" + name);
}

TEST(MessageQueue, KeepsOrderStampsNonDecreasingLogTimesAndCountsDropsAtItsBounds) {
  MessageQueue queue(QueueLimits{1000, 5});
  for (std::uint32_t i = 1; i <= 4; ++i) EXPECT_TRUE(queue.push(message(0, i, 100)));
  EXPECT_FALSE(queue.push(message(1, 5, 700)));  // 400 + 700 bytes > 1000
  EXPECT_TRUE(queue.push(message(1, 6, 600)));   // 1000 bytes: at the bound, accepted
  EXPECT_FALSE(queue.push(message(2, 7, 1)));    // a sixth message > 5
  EXPECT_EQ(queue.dropped(), 2u);
  EXPECT_EQ(queue.dropped_by_channel(), (std::map<std::uint16_t, std::uint64_t>{{1, 1}, {2, 1}}));
  EXPECT_EQ(queue.peak_bytes(), 1000u);

  std::vector<RecordedMessage> out;
  EXPECT_EQ(queue.pop_all(out, 0ms), 5u);
  ASSERT_EQ(out.size(), 5u);
  for (std::size_t i = 0; i < 4; ++i) EXPECT_EQ(out[i].sequence, i + 1);
  EXPECT_EQ(out[4].sequence, 6u);
  for (std::size_t i = 1; i < out.size(); ++i) EXPECT_LE(out[i - 1].log_time_ns, out[i].log_time_ns);
  EXPECT_GT(out[0].log_time_ns, 1'600'000'000'000'000'000ull);  // the Unix epoch's system clock, in ns
  EXPECT_EQ(queue.pop_all(out, 0ms), 0u);
  EXPECT_TRUE(queue.push(message(0, 8, 1000)));  // room again once taken
  queue.close();
  EXPECT_FALSE(queue.push(message(0, 9, 1)));
  EXPECT_EQ(queue.dropped(), 3u);
}

TEST(MessageQueue, PopAllWakesOnAPushFromAnotherThread) {
  MessageQueue queue;
  std::thread producer([&] {
    // Not an ordering the result depends on (a push before pop_all is taken as well): it makes the
    // consumer likely to be asleep in pop_all first, the path this test is for.
    std::this_thread::sleep_for(20ms);
    queue.push(message(0, 1, 10));
  });
  std::vector<RecordedMessage> out;
  std::size_t n = 0;
  for (int i = 0; i < 100 && n == 0; ++i) n = queue.pop_all(out, 100ms);  // bounded: 10 s at most
  producer.join();
  EXPECT_EQ(n, 1u);
}

TEST(Recording, ReadsBackWithTheMcapReader) {
  const fs::path file = temp_file("roundtrip.mcap");
  const fs::path scene = temp_file("scene.yaml");
  std::ofstream(scene) << "name: test\n";
  {
    auto recording = Recording::create(file);
    ASSERT_TRUE(recording) << recording.error().describe();
    auto images = recording->add_channel({"vantage/sensor/range_image", "vantage::msg::RangeImage", "sensor_data"});
    auto truth = recording->add_channel({"vantage/sim/true_joint_state", "vantage::msg::JointState", "state", true});
    auto joints = recording->add_channel({"vantage/arm/joint_state", "vantage::msg::JointState", "state"});
    ASSERT_TRUE(images && truth && joints);
    EXPECT_FALSE(recording->add_channel({"x", "vantage::msg::NoSuchType", "event"}));
    ASSERT_TRUE(recording->write_run_info({"run-1", "bunny", "bunny.yaml", "7", "paper", "kr5.urdf", "0.1.0", "host"}));
    ASSERT_TRUE(recording->attach_file(scene, "scene/scene.yaml", "application/yaml"));
    EXPECT_FALSE(recording->attach_file(temp_file("missing"), "x", "y"));
    std::vector<RecordedMessage> batch;
    MessageQueue queue;
    for (std::uint32_t i = 1; i <= 10; ++i) queue.push(message(*images, i, 3000 + i));
    for (std::uint32_t i = 1; i <= 3; ++i) queue.push(message(*truth, i, 40));
    queue.push(message(*joints, 1, 40));
    queue.pop_all(batch, 0ms);
    ASSERT_TRUE(recording->write_batch(batch));
    ASSERT_TRUE(recording->flush());
    EXPECT_EQ(recording->messages_in_file(), 14u);
    ASSERT_TRUE(recording->close());
    EXPECT_EQ(recording->messages(), 14u);
    const auto counts = recording->channel_counts();
    ASSERT_EQ(counts.size(), 3u);
    EXPECT_EQ(counts[*images].messages, 10u);
    EXPECT_EQ(counts[*images].bytes, 10u * 3000 + 55);
  }
  auto reader = mcap::Reader::open(file);
  ASSERT_TRUE(reader) << reader.error().describe();
  EXPECT_TRUE(reader->info().indexed);
  ASSERT_EQ(reader->schemas().size(), 2u);  // JointState once for both joint topics
  for (const auto& [id, schema] : reader->schemas()) {
    EXPECT_EQ(schema.encoding, "omgidl");
    const std::string text(reinterpret_cast<const char*>(schema.data.data()), schema.data.size());
    EXPECT_EQ(text, idl::schema_idl(schema.name));
  }
  ASSERT_EQ(reader->channels().size(), 3u);
  std::map<std::string, mcap::Channel> by_topic;
  for (const auto& [id, c] : reader->channels()) by_topic[c.topic] = c;
  EXPECT_EQ(by_topic.at("vantage/sensor/range_image").message_encoding, "cdr");
  EXPECT_EQ(by_topic.at("vantage/sensor/range_image").metadata.at("qos_role"), "sensor_data");
  EXPECT_EQ(reader->schemas().at(by_topic.at("vantage/sensor/range_image").schema_id).name, "vantage::msg::RangeImage");
  EXPECT_EQ(by_topic.at("vantage/sim/true_joint_state").metadata.at("simulation_only"), "true");
  EXPECT_FALSE(by_topic.at("vantage/arm/joint_state").metadata.contains("simulation_only"));
  EXPECT_EQ(reader->statistics().message_count, 14u);

  auto metadata = reader->read_all_metadata();
  ASSERT_TRUE(metadata);
  ASSERT_EQ(metadata->size(), 1u);
  EXPECT_EQ((*metadata)[0].name, "run");
  EXPECT_EQ((*metadata)[0].metadata.at("run_id"), "run-1");
  EXPECT_EQ((*metadata)[0].metadata.at("seed"), "7");
  ASSERT_EQ(reader->attachment_indexes().size(), 1u);
  auto attachment = reader->read_attachment(reader->attachment_indexes()[0]);
  ASSERT_TRUE(attachment);
  EXPECT_EQ(attachment->name, "scene/scene.yaml");
  EXPECT_EQ(std::string(reinterpret_cast<const char*>(attachment->data.data()), attachment->data.size()), "name: test\n");

  std::map<std::uint16_t, std::uint32_t> next;
  auto n = reader->read_messages([&](const mcap::MessageView& m) {
    const std::uint32_t expected_sequence = ++next[m.channel_id];
    EXPECT_EQ(m.sequence, expected_sequence);
    const auto expected = message(m.channel_id, m.sequence, m.data.size());
    EXPECT_EQ(m.publish_time_ns, expected.publish_time_ns);
    EXPECT_TRUE(std::equal(m.data.begin(), m.data.end(), reinterpret_cast<const std::byte*>(expected.data.data())));
    return true;
  });
  ASSERT_TRUE(n);
  EXPECT_EQ(*n, 14u);
  fs::remove(file);
  fs::remove(scene);
}

TEST(Recording, RefusesAFileItCannotCreate) {
  auto recording = Recording::create("/proc/no/such/dir/run.mcap");
  ASSERT_FALSE(recording);
  EXPECT_NE(recording.error().message.find("/proc/no/such/dir/run.mcap"), std::string::npos) << recording.error().message;
}

}  // namespace
}  // namespace vantage::recorder
