// vantage_record as a process (label dds): SIGINT writes the summary and exits 0; kill -9 mid-
// stream leaves a file from which the reader's recovery gets every message up to the last complete
// chunk, a gap-free prefix of what was sent, byte for byte.
#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <filesystem>
#include <regex>
#include <thread>


#include "support/child_process.hpp"
#include "serialized.hpp"
#include "support/test_images.hpp"
#include "support/write_retrying.hpp"
#include "vantage/dds/convert.hpp"
#include "vantage/dds/domain.hpp"
#include "vantage/dds/types.hpp"
#include "vantage/mcap/reader.hpp"

namespace vantage::recorder {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;
using dds::testing::ChildProcess;

using vantage::test::serialized;

struct RecorderProcess : ::testing::Test {
  int domain = dds::test_domain_id();
  fs::path file = fs::temp_directory_path() / ("recorder_process_" + std::to_string(::getpid()) + ".mcap");
  dds::Participant publisher{dds::ParticipantOptions().with_name("publisher").with_domain(domain)};
  dds::Writer<msg::RangeImage> images = publisher.writer(dds::topics::kRangeImage);
  dds::Reader<msg::ServiceStatus> statuses = publisher.reader(dds::topics::kStatus);
  ~RecorderProcess() override { fs::remove(file); }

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

TEST_F(RecorderProcess, SigintWritesTheSummaryAndExitsZero) {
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

/// Publishes `count` messages made by `make(i)` every `period`, kills the recorder with -9 right
/// after the last, and checks what the reader's recovery gets back: a gap-free prefix of what was
/// sent, byte for byte, and at least what the recorder's last heartbeat said was in the file.
template <typename T, typename Make>
void kill_mid_stream(RecorderProcess& test, const dds::Topic<T>& topic, Make make, std::uint32_t count,
                     std::chrono::milliseconds period) {
  auto writer = test.publisher.writer(topic);
  auto recorder = test.start_recorder();
  ASSERT_TRUE(writer.wait_for_matched(1, 10s));
  std::vector<T> sent;
  std::uint64_t claimed = 0;
  for (std::uint32_t i = 1; i <= count; ++i) {
    sent.push_back(make(i));
    ASSERT_TRUE(dds::testing::write_retrying(writer, sent.back()));
    if (auto n = test.messages_in_file()) claimed = *n;
    std::this_thread::sleep_for(period);  // paces the stream, so the kill lands mid-stream
  }
  recorder->signal(SIGKILL);
  EXPECT_EQ(recorder->wait(10s), 128 + SIGKILL);

  auto reader = mcap::Reader::open(test.file);
  ASSERT_TRUE(reader) << reader.error().describe();
  EXPECT_TRUE(reader->info().truncated);
  EXPECT_FALSE(reader->info().indexed);
  std::uint16_t channel = UINT16_MAX;
  for (const auto& [id, c] : reader->channels()) {
    if (c.topic == topic.name) channel = id;
  }
  ASSERT_NE(channel, UINT16_MAX);
  std::vector<std::vector<std::byte>> got;
  std::vector<std::uint32_t> sequences;
  std::uint64_t all_messages = 0;
  ASSERT_TRUE(reader->read_messages([&](const mcap::MessageView& m) {
    ++all_messages;
    if (m.channel_id != channel) return true;
    got.emplace_back(m.data.begin(), m.data.end());
    sequences.push_back(m.sequence);
    return true;
  }));
  ASSERT_LE(got.size(), sent.size());
  for (std::size_t i = 0; i < got.size(); ++i) {
    EXPECT_EQ(sequences[i], i + 1);
    EXPECT_EQ(got[i], serialized(sent[i])) << topic.name << " message " << i;
  }
  EXPECT_GT(got.size(), 0u);
  EXPECT_GE(all_messages, claimed);  // the claim counts every topic (heartbeats too)
  std::printf("kill -9 after %zu messages on %s (one every %lld ms): %zu recovered (sequences 1..%zu; %llu messages of "
              "every topic, in %u complete chunks), %zu lost (sequences %zu..%zu); the last heartbeat before the kill "
              "said %llu messages were in the file; %llu bytes cut off (%s)\n",
              sent.size(), std::string(topic.name).c_str(), static_cast<long long>(period.count()), got.size(),
              got.size(), static_cast<unsigned long long>(all_messages), reader->statistics().chunk_count,
              sent.size() - got.size(), got.size() + 1, sent.size(), static_cast<unsigned long long>(claimed),
              static_cast<unsigned long long>(reader->info().lost_bytes), reader->info().reason.c_str());

  mcap::VerifyOptions verify_options;
  verify_options.allow_truncated = true;
  auto report = mcap::verify(test.file, verify_options);
  ASSERT_TRUE(report) << report.error().describe();
  EXPECT_TRUE(report->truncated);
}

// Range images fill the 1 MB chunks every four images: what is lost is the open chunk.
TEST_F(RecorderProcess, KillNineDuringRangeImagesKeepsEveryCompleteChunk) {
  kill_mid_stream(*this, dds::topics::kRangeImage, [](std::uint32_t i) { return dds::testing::pattern_image(200 + i, i); },
                  100, 25ms);
}

// Small messages never fill a chunk: only the 1 s flush writes them, so at most ~1 s is lost.
TEST_F(RecorderProcess, KillNineDuringSmallMessagesLosesAtMostTheLastFlushPeriod) {
  kill_mid_stream(*this, dds::topics::kScanRequest, [](std::uint32_t i) {
    msg::ScanRequest m;
    m.header(dds::make_header("process-test", i, "world"));
    m.request_id(i);
    return m;
  }, 150, 20ms);
}

}  // namespace
}  // namespace vantage::recorder
