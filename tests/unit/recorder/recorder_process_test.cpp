// vantage_record as a process (label dds): SIGINT writes the summary and exits 0; kill -9 mid-
// stream leaves a file from which the reader's recovery gets every message up to the last complete
// chunk, a gap-free prefix of what was sent, byte for byte.
#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <filesystem>
#include <regex>
#include <thread>

#include <fastdds/rtps/common/SerializedPayload.h>

#include "support/child_process.hpp"
#include "support/test_images.hpp"
#include "support/write_retrying.hpp"
#include "vantage/dds/domain.hpp"
#include "vantage/dds/types.hpp"
#include "vantage/mcap/reader.hpp"

namespace vantage::recorder {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;
using dds::testing::ChildProcess;

template <typename T>
std::vector<std::byte> serialized(const T& sample) {
  typename dds::TypeSupportOf<T>::PubSub type;
  T copy = sample;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(type.getSerializedSizeProvider(&copy)());
  EXPECT_TRUE(type.serialize(&copy, &payload));
  const auto* begin = reinterpret_cast<const std::byte*>(payload.data);
  return {begin, begin + payload.length};
}

struct ProcessTest : ::testing::Test {
  int domain = dds::test_domain_id();
  fs::path file = fs::temp_directory_path() / ("recorder_process_" + std::to_string(::getpid()) + ".mcap");
  dds::Participant publisher{dds::ParticipantOptions().with_name("publisher").with_domain(domain)};
  dds::Writer<msg::RangeImage> images = publisher.writer(dds::topics::kRangeImage);
  dds::Reader<msg::ServiceStatus> statuses = publisher.reader(dds::topics::kStatus);
  ~ProcessTest() override { fs::remove(file); }

  std::unique_ptr<ChildProcess> start_recorder() {
    auto child = std::make_unique<ChildProcess>(VANTAGE_RECORD, std::vector<std::string>{
        "--domain", std::to_string(domain), "--file", file.string(), "--run-id", "process-test", "--seed", "3"});
    EXPECT_TRUE(child->wait_for_output("ready", 20s)) << child->output();
    EXPECT_TRUE(images.wait_for_matched(1, 10s)) << child->output();
    return child;
  }

  /// The recorder's latest heartbeat's count of messages already in the file, if one came.
  std::optional<std::uint64_t> messages_in_file() {
    std::optional<std::uint64_t> in_file;
    static const std::regex kInFile(R"(, (\d+) in )");
    while (auto s = statuses.take()) {
      std::smatch match;
      const std::string detail = s->detail().to_string();
      if (s->service().to_string() == "recorder" && std::regex_search(detail, match, kInFile)) {
        in_file = std::stoull(match[1].str());
      }
    }
    return in_file;
  }
};

TEST_F(ProcessTest, SigintWritesTheSummaryAndExitsZero) {
  auto recorder = start_recorder();
  std::vector<msg::RangeImage> sent;
  for (std::uint32_t i = 1; i <= 20; ++i) {
    sent.push_back(dds::testing::pattern_image(100 + i, i));
    ASSERT_TRUE(dds::testing::write_retrying(images, sent.back()));
  }
  ASSERT_TRUE(images.wait_for_acknowledgments(10s));  // every image is in the recorder's queue
  recorder->signal(SIGINT);
  ASSERT_EQ(recorder->wait(20s), 0) << recorder->output();
  EXPECT_NE(recorder->output().find("0 dropped, 0 lost"), std::string::npos) << recorder->output();

  auto report = mcap::verify(file);
  ASSERT_TRUE(report) << report.error().describe();
  EXPECT_TRUE(report->has_summary);
  auto reader = mcap::Reader::open(file);
  ASSERT_TRUE(reader) << reader.error().describe();
  EXPECT_TRUE(reader->info().indexed);
  EXPECT_TRUE(reader->has_statistics_record());
  std::uint16_t image_channel = 0;
  for (const auto& [id, c] : reader->channels()) {
    if (c.topic == dds::topics::kRangeImage.name) image_channel = id;
  }
  EXPECT_EQ(reader->statistics().channel_message_counts.at(image_channel), 20u);
  std::vector<std::vector<std::byte>> got;
  ASSERT_TRUE(reader->read_messages(
      [&](const mcap::MessageView& m) {
        got.emplace_back(m.data.begin(), m.data.end());
        return true;
      },
      mcap::ReadOptions{{image_channel}}));
  ASSERT_EQ(got.size(), sent.size());
  for (std::size_t i = 0; i < sent.size(); ++i) EXPECT_EQ(got[i], serialized(sent[i])) << "image " << i;

  auto metadata = reader->read_all_metadata();
  ASSERT_TRUE(metadata);
  std::map<std::string, std::map<std::string, std::string>> by_name;
  for (const auto& m : *metadata) by_name[m.name] = m.metadata;
  EXPECT_EQ(by_name.at("run").at("run_id"), "process-test");
  EXPECT_EQ(by_name.at("run").at("seed"), "3");
  EXPECT_EQ(by_name.at("recorder").at("dropped"), "0");
  EXPECT_EQ(by_name.at("recorder").at("lost"), "0");
}

TEST_F(ProcessTest, KillNineMidStreamKeepsEveryMessageUpToTheLastCompleteChunk) {
  auto recorder = start_recorder();
  std::vector<msg::RangeImage> sent;
  std::uint64_t claimed = 0;  // what the recorder's last heartbeat said was in the file
  // ~40 images a second for ~2.5 s, then kill -9 while the stream goes on.
  for (std::uint32_t i = 1; i <= 100; ++i) {
    sent.push_back(dds::testing::pattern_image(200 + i, i));
    ASSERT_TRUE(dds::testing::write_retrying(images, sent.back()));
    if (auto n = messages_in_file()) claimed = *n;
    std::this_thread::sleep_for(25ms);
  }
  recorder->signal(SIGKILL);
  EXPECT_EQ(recorder->wait(10s), 128 + SIGKILL);

  auto reader = mcap::Reader::open(file);
  ASSERT_TRUE(reader) << reader.error().describe();
  EXPECT_TRUE(reader->info().truncated);
  EXPECT_FALSE(reader->info().indexed);
  std::uint16_t image_channel = UINT16_MAX;
  for (const auto& [id, c] : reader->channels()) {
    if (c.topic == dds::topics::kRangeImage.name) image_channel = id;
  }
  ASSERT_NE(image_channel, UINT16_MAX);
  std::vector<std::vector<std::byte>> got;
  std::vector<std::uint32_t> sequences;
  std::uint64_t all_messages = 0;
  ASSERT_TRUE(reader->read_messages([&](const mcap::MessageView& m) {
    ++all_messages;
    if (m.channel_id != image_channel) return true;
    got.emplace_back(m.data.begin(), m.data.end());
    sequences.push_back(m.sequence);
    return true;
  }));
  // A gap-free prefix of what was sent, byte for byte, at least what the recorder said was durable.
  ASSERT_LE(got.size(), sent.size());
  for (std::size_t i = 0; i < got.size(); ++i) {
    EXPECT_EQ(sequences[i], i + 1);
    EXPECT_EQ(got[i], serialized(sent[i])) << "image " << i;
  }
  EXPECT_GT(got.size(), 0u);
  const std::uint64_t images_claimed = claimed;  // heartbeats and images: the claim covers both
  EXPECT_GE(all_messages, images_claimed);
  std::printf("kill -9 after %zu images: %zu recovered (sequences 1..%zu, %llu messages of every topic), %zu lost "
              "(sequences %zu..%zu); the last heartbeat before the kill said %llu messages were in the file; "
              "%llu bytes cut off (%s)\n",
              sent.size(), got.size(), got.size(), static_cast<unsigned long long>(all_messages), sent.size() - got.size(),
              got.size() + 1, sent.size(), static_cast<unsigned long long>(claimed),
              static_cast<unsigned long long>(reader->info().lost_bytes), reader->info().reason.c_str());

  auto report = mcap::verify(file, mcap::VerifyOptions{.allow_truncated = true});
  ASSERT_TRUE(report) << report.error().describe();
  EXPECT_TRUE(report->truncated);
}

}  // namespace
}  // namespace vantage::recorder
