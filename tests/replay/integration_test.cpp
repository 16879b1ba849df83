// DDS-recorded integration tests (label replay). The fixture (replay_record_bunny_run) records a
// short bunny run with vantage_launch; each test starts one service alone on a fresh domain, feeds
// it the recording's inputs with vantage_replay, and compares what it publishes with what the same
// service published in the recorded run. And the replayer itself: the sensor swapped for the
// recording under a live pipeline, a replay recorded again byte for byte, a cut, a corrupt and a
// foreign recording.
#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <fmt/format.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "support/child_process.hpp"
#include "vantage/dds/domain.hpp"
#include "vantage/dds/raw.hpp"
#include "vantage/dds/status_names.hpp"
#include "vantage/mcap/reader.hpp"
#include "vantage/mcap/writer.hpp"

namespace vantage {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;
using dds::testing::ChildProcess;

const fs::path kRunDir = VANTAGE_REPLAY_RUN_DIR;
const fs::path kRecording = kRunDir / "run.mcap";
const std::string kBin = VANTAGE_BIN_DIR;

struct Recorded {
  std::uint64_t log_time_ns = 0;
  std::vector<std::uint8_t> bytes;
};

/// Every message of `topic` in `file`, in log-time order.
std::vector<Recorded> read_topic(const fs::path& file, std::string_view topic) {
  std::vector<Recorded> out;
  auto reader = mcap::Reader::open(file);
  EXPECT_TRUE(reader) << reader.error().describe();
  if (!reader) return out;
  mcap::ReadOptions options;
  for (const auto& [id, c] : reader->channels()) {
    if (c.topic == topic) options.channels.insert(id);
  }
  if (options.channels.empty()) return out;
  auto n = reader->read_messages(
      [&](const mcap::MessageView& m) {
        const auto* begin = reinterpret_cast<const std::uint8_t*>(m.data.data());
        out.push_back({m.log_time_ns, {begin, begin + m.data.size()}});
        return true;
      },
      options);
  EXPECT_TRUE(n) << n.error().describe();
  return out;
}

std::map<std::string, std::string> run_info(const fs::path& file) {
  auto reader = mcap::Reader::open(file);
  if (!reader) return {};
  auto metadata = reader->read_all_metadata();
  if (!metadata) return {};
  for (const auto& m : *metadata) {
    if (m.name == "run") return m.metadata;
  }
  return {};
}

template <typename T>
T decode(const std::vector<std::uint8_t>& bytes) {
  auto m = dds::from_cdr<T>(bytes);
  EXPECT_TRUE(m) << m.error().describe();
  return m ? *m : T{};
}

/// `live` encoded with the recorded message's header stamp (the one field a service fills from the
/// clock when it publishes), to compare with the recorded message's encoding. Encodings, not the
/// received bytes: Fast CDR 1.x skips alignment padding without writing it, so a writer's padding
/// bytes hold whatever its reused buffer held before (a recorded RegisteredScan carried a 't' of an
/// earlier reason text at byte 83); every field's bytes are compared.
template <typename T>
std::vector<std::uint8_t> with_recorded_stamp(T live, const T& recorded) {
  msg::Header header = live.header();
  header.stamp_ns(recorded.header().stamp_ns());
  live.header(header);
  return dds::to_cdr(live);
}

/// "" when equal, else where two byte strings first differ (gtest would print both whole).
template <typename A, typename B>
std::string difference(const A& a, const B& b) {
  const std::size_t n = std::min(a.size(), b.size());
  for (std::size_t i = 0; i < n; ++i) {
    if (a[i] != b[i]) return fmt::format("{} and {} bytes, first difference at byte {}", a.size(), b.size(), i);
  }
  return a.size() == b.size() ? std::string() : fmt::format("{} and {} bytes, equal up to {}", a.size(), b.size(), n);
}

struct ReplayTest : ::testing::Test {
  int domain = dds::test_domain_id();
  fs::path tmp = fs::temp_directory_path() /
                 ("replay_it_" + std::to_string(::getpid()) + "_" +
                  ::testing::UnitTest::GetInstance()->current_test_info()->name());
  std::string run_id;
  dds::Participant participant{dds::ParticipantOptions().with_name("replay_test").with_domain(domain)};
  dds::Reader<msg::ServiceStatus> statuses = participant.reader(dds::topics::kStatus);

  void SetUp() override {
    // As in the fixture's run (tests/replay/CMakeLists.txt): the services started here inherit it.
    ::setenv("OMP_NUM_THREADS", "2", 1);
    ::setenv("OMP_WAIT_POLICY", "passive", 1);
    ASSERT_TRUE(fs::exists(kRecording)) << kRecording << " is made by the ctest fixture replay_record_bunny_run";
    run_id = run_info(kRecording)["run_id"];
    ASSERT_FALSE(run_id.empty());
    fs::remove_all(tmp);
    fs::create_directories(tmp);
  }
  void TearDown() override { fs::remove_all(tmp); }

  std::unique_ptr<ChildProcess> start(const std::string& binary, const std::vector<std::string>& args) {
    return std::make_unique<ChildProcess>(kBin + "/" + binary, args);
  }

  /// Waits until `service`'s heartbeat says ready (or busy).
  bool wait_ready(const std::string& service, std::chrono::seconds timeout) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < deadline) {
      if (auto s = statuses.wait_take(100ms)) {
        if (s->service().to_string() == service && (s->state() == msg::kStateReady || s->state() == msg::kStateBusy)) {
          return true;
        }
      }
    }
    return false;
  }

  /// Runs vantage_replay on the domain to its end; its exit code (-1: it did not end in time).
  int replay(std::vector<std::string> args, std::string& output, std::chrono::seconds timeout = 240s) {
    args.insert(args.begin(), {"--domain", std::to_string(domain)});
    ChildProcess child(kBin + "/vantage_replay", args);
    const int code = child.wait(timeout);
    output = child.output();
    return code;
  }

  /// Takes raw samples from `reader` until there are `count` or `timeout` passes.
  static std::vector<std::vector<std::uint8_t>> collect(dds::Reader<dds::RawSample>& reader, std::size_t count,
                                                        std::chrono::seconds timeout) {
    std::vector<std::vector<std::uint8_t>> out;
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (out.size() < count && std::chrono::steady_clock::now() < deadline) {
      if (auto s = reader.wait_take(100ms)) out.push_back(std::move(s->bytes));
    }
    return out;
  }

  /// Waits until `service`'s heartbeat says its writer of `topic` has matched a reader: ours, the
  /// only reader of that output in these tests.
  bool wait_output_matched(std::string_view service, std::string_view topic, std::chrono::seconds timeout) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < deadline) {
      auto s = statuses.wait_take(100ms);
      if (!s || s->service().to_string() != service) continue;
      for (const auto& o : s->outputs()) {
        if (o.topic().to_string() == topic && o.matched_readers() >= 1) return true;
      }
    }
    return false;
  }

  /// A reader of `service`'s volatile output, matched both ways: matching is one-sided
  /// (docs/architecture.md), so besides our reader's match we wait for the service's writer's, which
  /// its heartbeat reports (ServiceStatus.outputs) as soon as it changes.
  template <typename T>
  dds::Reader<dds::RawSample> output_reader(std::string_view service, const dds::Topic<T>& topic) {
    auto reader = participant.raw_reader(topic);
    EXPECT_TRUE(reader.wait_for_matched(1, 60s)) << topic.name << ": the service's writer never matched";
    EXPECT_TRUE(wait_output_matched(service, topic.name, 60s)) << service << " never matched our reader of " << topic.name;
    return reader;
  }
};

// 1. Mapping fed the recorded range images and registered scans publishes the recorded deltas.
// Started with the recorded run's first version, it numbers them the same; the one field that
// differs is header.stamp_ns, which mapping sets from the clock when it publishes a delta. The
// payload (the encoded voxel changes) is equal byte for byte, and so is every other field's
// encoding (with_recorded_stamp: why encodings and not the received bytes).
TEST_F(ReplayTest, MappingPublishesTheRecordedMapDeltasByteForByte) {
  const auto recorded = read_topic(kRecording, dds::topics::kMapDelta.name);
  ASSERT_GE(recorded.size(), 3u) << "the seed delta and one per scan";
  const std::uint64_t first_version = decode<msg::MapDelta>(recorded.front().bytes).base_version();
  auto deltas = participant.raw_reader(dds::topics::kMapDelta);  // durable: gets the seed delta too
  auto mapping = start("vantage_mapping", {"--scene", "bunny", "--domain", std::to_string(domain), "--run-id", run_id,
                                           "--initial-version", std::to_string(first_version), "--out", tmp.string()});
  ASSERT_TRUE(wait_ready("mapping", 60s)) << mapping->output();
  std::string out;
  ASSERT_EQ(replay({kRecording.string(), "--topics", "vantage/sensor/range_image", "vantage/model/registered_scan",
                    "--fast", "--wait-readers", "30"},
                   out),
            0)
      << out;
  const auto live = collect(deltas, recorded.size(), 60s);
  mapping->signal(SIGTERM);
  EXPECT_EQ(mapping->wait(30s), 0) << mapping->output();
  ASSERT_EQ(live.size(), recorded.size()) << mapping->output();
  for (std::size_t i = 0; i < live.size(); ++i) {
    const auto r = decode<msg::MapDelta>(recorded[i].bytes);
    const auto l = decode<msg::MapDelta>(live[i]);
    EXPECT_EQ(l.header().scan_sequence(), r.header().scan_sequence()) << "delta " << i;
    EXPECT_EQ(l.new_version(), r.new_version()) << "delta " << i;
    EXPECT_EQ(difference(l.payload(), r.payload()), "") << "delta " << i << ": the encoded voxel changes";
    EXPECT_EQ(difference(with_recorded_stamp(l, r), dds::to_cdr(r)), "") << "delta " << i << ": every field but the stamp";
  }
}

// 2. Registration fed the recorded range images publishes the recorded registered poses and model
// updates: exactly (ICP's OpenMP reductions have a fixed order; the fixture and this test run with
// OMP_NUM_THREADS=2). Only header.stamp_ns, the clock at publication, differs.
TEST_F(ReplayTest, RegistrationPublishesTheRecordedPosesAndModelUpdatesExactly) {
  const auto recorded_scans = read_topic(kRecording, dds::topics::kRegisteredScan.name);
  const auto recorded_updates = read_topic(kRecording, dds::topics::kModelUpdate.name);
  ASSERT_GE(recorded_scans.size(), 3u);
  const auto icp = std::count_if(recorded_scans.begin(), recorded_scans.end(), [](const Recorded& m) {
    return decode<msg::RegisteredScan>(m.bytes).status() == msg::kRegistrationOk;
  });
  ASSERT_GE(icp, 1) << "the fixture's run registered no scan by ICP: nothing to compare ICP's poses with";
  auto registration = start("vantage_registration", {"--scene", "bunny", "--domain", std::to_string(domain), "--run-id",
                                                     run_id, "--out", tmp.string()});
  ASSERT_TRUE(wait_ready("registration", 60s)) << registration->output();
  auto scans = output_reader(dds::status_names::kRegistration, dds::topics::kRegisteredScan);
  auto updates = output_reader(dds::status_names::kRegistration, dds::topics::kModelUpdate);
  std::string out;
  ASSERT_EQ(replay({kRecording.string(), "--topics", "vantage/sensor/range_image", "--fast", "--wait-readers", "30"}, out), 0)
      << out;
  const auto live_scans = collect(scans, recorded_scans.size(), 120s);
  const auto live_updates = collect(updates, recorded_updates.size(), 30s);
  registration->signal(SIGTERM);
  EXPECT_EQ(registration->wait(60s), 0) << registration->output();
  ASSERT_EQ(live_scans.size(), recorded_scans.size()) << registration->output();
  double max_difference = 0.0;
  for (std::size_t i = 0; i < live_scans.size(); ++i) {
    const auto r = decode<msg::RegisteredScan>(recorded_scans[i].bytes);
    const auto l = decode<msg::RegisteredScan>(live_scans[i]);
    EXPECT_EQ(l.header().scan_sequence(), r.header().scan_sequence()) << "scan " << i;
    EXPECT_EQ(l.status(), r.status()) << "scan " << i << ": " << l.reason().to_string();
    const auto& lp = l.T_world_sensor();
    const auto& rp = r.T_world_sensor();
    for (const auto& [a, b] : {std::pair{lp.position().x(), rp.position().x()}, {lp.position().y(), rp.position().y()},
                               {lp.position().z(), rp.position().z()}, {lp.orientation().x(), rp.orientation().x()},
                               {lp.orientation().y(), rp.orientation().y()}, {lp.orientation().z(), rp.orientation().z()},
                               {lp.orientation().w(), rp.orientation().w()}}) {
      max_difference = std::max(max_difference, std::abs(a - b));
    }
    EXPECT_EQ(difference(with_recorded_stamp(l, r), dds::to_cdr(r)), "")
        << "scan " << i << ": every field but the stamp; reason '" << l.reason().to_string() << "', recorded '"
        << r.reason().to_string() << "'; rmse " << l.fitness_rmse_m() << " / " << r.fitness_rmse_m() << ", inliers "
        << l.inlier_fraction() << " / " << r.inlier_fraction() << ", model version " << l.model_version() << " / "
        << r.model_version();
  }
  EXPECT_LE(max_difference, 1e-9);
  std::printf("registered poses: %zu scans (%ld by ICP), largest difference from the recorded ones %.3g\n",
              live_scans.size(), static_cast<long>(icp), max_difference);
  ASSERT_EQ(live_updates.size(), recorded_updates.size());
  for (std::size_t i = 0; i < live_updates.size(); ++i) {
    const auto r = decode<msg::ModelUpdate>(recorded_updates[i].bytes);
    EXPECT_EQ(difference(with_recorded_stamp(decode<msg::ModelUpdate>(live_updates[i]), r), dds::to_cdr(r)), "")
        << "model update " << i << " (" << r.points().size() << " points)";
  }
}

// 3. NBV fed the recorded map snapshot and deltas, model updates, range images, registered scans
// and requests answers with the recorded candidates. The replay waits for each answer before it
// goes on (--await-replies), so the NBV holds exactly the state it answered from in the recorded
// run. Its search has no time budget (the request's budget bounds only the wait for versions), so
// everything is compared but planning_time_s (measured) and header.stamp_ns (the clock).
TEST_F(ReplayTest, NbvAnswersWithTheRecordedCandidates) {
  const auto recorded = read_topic(kRecording, dds::topics::kViewCandidates.name);
  ASSERT_GE(recorded.size(), 3u);
  const auto info = run_info(kRecording);
  auto nbv = start("vantage_nbv", {"--scene", "bunny", "--domain", std::to_string(domain), "--run-id", run_id, "--seed",
                                   info.at("seed")});
  ASSERT_TRUE(wait_ready("nbv", 90s)) << nbv->output();
  auto candidates = output_reader(dds::status_names::kNbv, dds::topics::kViewCandidates);
  std::string out;
  ASSERT_EQ(replay({kRecording.string(), "--topics", "vantage/map/snapshot", "vantage/map/delta", "vantage/model/update",
                    "vantage/sensor/range_image", "vantage/model/registered_scan", "vantage/nbv/request", "--fast",
                    "--await-replies", "--wait-readers", "30"},
                   out),
            0)
      << out << nbv->output();
  const auto live = collect(candidates, recorded.size(), 30s);
  nbv->signal(SIGTERM);
  EXPECT_EQ(nbv->wait(30s), 0) << nbv->output();
  ASSERT_EQ(live.size(), recorded.size()) << nbv->output();
  std::size_t compared = 0;
  for (std::size_t i = 0; i < live.size(); ++i) {
    const auto r = decode<msg::ViewCandidates>(recorded[i].bytes);
    auto l = decode<msg::ViewCandidates>(live[i]);
    ASSERT_EQ(l.request_id(), r.request_id()) << "answer " << i;
    EXPECT_EQ(l.status(), r.status()) << "request " << r.request_id() << ": " << l.reason().to_string();
    ASSERT_EQ(l.candidates().size(), r.candidates().size()) << "request " << r.request_id();
    for (std::size_t k = 0; k < l.candidates().size(); ++k) {
      EXPECT_EQ(l.candidates()[k].score(), r.candidates()[k].score()) << "request " << r.request_id() << " candidate " << k;
      EXPECT_EQ(l.candidates()[k].target_count(), r.candidates()[k].target_count());
    }
    l.planning_time_s(r.planning_time_s());
    EXPECT_EQ(difference(with_recorded_stamp(l, r), dds::to_cdr(r)), "") << "request " << r.request_id() << ": all but the times";
    compared += l.candidates().size();
  }
  std::printf("nbv: %zu answers, %zu candidates equal to the recorded ones\n", live.size(), compared);
}

// The sensor swapped at its interface: the pipeline without vantage_sensor_sim, and vantage_replay
// --as sensor_sim answering each scan request with the recorded image of that scan. The run ends
// normally and its own recording shows the recorded ranges under the live run's ids.
TEST_F(ReplayTest, ThePipelineRunsOnTheRecordedSensor) {
  const auto recorded_images = read_topic(kRecording, dds::topics::kRangeImage.name);
  ASSERT_FALSE(recorded_images.empty());
  auto stand_in = start("vantage_replay", {"--as", "sensor_sim", "--domain", std::to_string(domain), kRecording.string()});
  ASSERT_TRUE(stand_in->wait_for_output("ready", 30s)) << stand_in->output();
  const fs::path run = tmp / "run";
  // The same view budget as the recorded run: its scans are the ones there are.
  auto launch = start("vantage_launch", {"--scene", "bunny", "--max-views", "12", "--seed", "1", "--compute-budget", "0", "--domain",
                                         std::to_string(domain), "--skip", "sensor_sim", "--no-report", "--out", run.string()});
  int code = launch->wait(300s);
  if (code < 0) {  // never leave the launcher's children behind
    launch->signal(SIGINT);
    code = launch->wait(30s);
  }
  stand_in->signal(SIGINT);
  EXPECT_GE(stand_in->wait(20s), 0) << stand_in->output();
  ASSERT_EQ(code, 0) << launch->output() << "\nstand-in:\n" << stand_in->output();

  std::ifstream in(run / "run.json");
  std::stringstream text;
  text << in.rdbuf();
  const auto run_json = nlohmann::json::parse(text.str());
  EXPECT_GE(run_json.at("iterations").size(), 1u);
  const auto new_id = run_info(run / "run.mcap")["run_id"];
  const auto requests = read_topic(run / "run.mcap", dds::topics::kScanRequest.name);
  const auto images = read_topic(run / "run.mcap", dds::topics::kRangeImage.name);
  ASSERT_FALSE(images.empty());
  EXPECT_EQ(images.size(), requests.size()) << stand_in->output();
  std::map<std::uint64_t, msg::RangeImage> recorded_by_sequence;
  for (const auto& r : recorded_images) {
    auto m = decode<msg::RangeImage>(r.bytes);
    recorded_by_sequence.emplace(m.header().scan_sequence(), m);
  }
  for (std::size_t i = 0; i < images.size() && i < requests.size(); ++i) {
    const auto request = decode<msg::ScanRequest>(requests[i].bytes);
    const auto image = decode<msg::RangeImage>(images[i].bytes);
    EXPECT_EQ(image.request_id(), request.request_id()) << "scan " << i;
    EXPECT_EQ(image.header().scan_sequence(), request.header().scan_sequence());
    EXPECT_EQ(image.header().run_id().to_string(), new_id);
    ASSERT_TRUE(recorded_by_sequence.contains(image.header().scan_sequence()));
    auto expected = recorded_by_sequence.at(image.header().scan_sequence());
    expected.header(image.header());
    expected.request_id(image.request_id());
    EXPECT_EQ(difference(dds::to_cdr(image), dds::to_cdr(expected)), "") << "scan " << i << ": the recorded ranges, pose and joints";
  }
  EXPECT_NE(stand_in->output().find(fmt::format("{} scan requests answered, 0 without", images.size())), std::string::npos)
      << stand_in->output();
}

// A replay of every topic at the readers' pace, recorded again by vantage_record, gives back every
// message of every topic, in order, byte for byte.
TEST_F(ReplayTest, AReplayRecordedAgainIsTheRecordingByteForByte) {
  const fs::path again = tmp / "again.mcap";
  auto recorder = start("vantage_record", {"--domain", std::to_string(domain), "--file", again.string()});
  ASSERT_TRUE(recorder->wait_for_output("ready", 30s)) << recorder->output();
  std::string out;
  ASSERT_EQ(replay({kRecording.string(), "--fast", "--wait-readers", "30"}, out), 0) << out;
  recorder->signal(SIGINT);
  ASSERT_EQ(recorder->wait(30s), 0) << recorder->output();
  std::size_t messages = 0;
  dds::topics::for_each([&](const auto& topic) {
    const auto original = read_topic(kRecording, topic.name);
    auto replayed = read_topic(again, topic.name);
    if (topic.name == dds::topics::kStatus.name) {
      // This recorder's own heartbeats (no run id) are recorded too: leave them out. The recorded
      // run's recorder may have published one without a run id as well (a status publisher's first
      // heartbeat goes out before its run id is set): that one is in the original, byte for byte.
      std::erase_if(replayed, [&original](const Recorded& m) {
        const auto s = decode<msg::ServiceStatus>(m.bytes);
        const bool ours = s.service().to_string() == "recorder" && s.header().run_id().to_string().empty();
        return ours && std::none_of(original.begin(), original.end(), [&m](const Recorded& o) { return o.bytes == m.bytes; });
      });
    }
    ASSERT_EQ(replayed.size(), original.size()) << topic.name;
    for (std::size_t i = 0; i < original.size(); ++i) {
      ASSERT_EQ(difference(replayed[i].bytes, original[i].bytes), "") << topic.name << " message " << i;
    }
    messages += original.size();
  });
  std::printf("%zu messages on %d topics replayed and recorded again, byte for byte\n", messages, dds::topics::kCount);
}

/// A copy of `from` with the schema of `type` changed by `edit` (another version of the messages).
void copy_with_schema(const fs::path& from, const fs::path& to, const std::string& type,
                      const std::function<void(std::string&)>& edit) {
  auto reader = mcap::Reader::open(from);
  ASSERT_TRUE(reader);
  auto writer = mcap::Writer::open(to);
  ASSERT_TRUE(writer);
  std::map<std::uint16_t, std::uint16_t> schema_ids, channel_ids;
  for (const auto& [id, s] : reader->schemas()) {
    std::string text(reinterpret_cast<const char*>(s.data.data()), s.data.size());
    if (s.name == type) edit(text);
    schema_ids[id] = writer->add_schema(s.name, s.encoding, std::as_bytes(std::span(text.data(), text.size())));
  }
  for (const auto& [id, c] : reader->channels()) {
    channel_ids[id] = writer->add_channel(schema_ids[c.schema_id], c.topic, c.message_encoding, c.metadata);
  }
  ASSERT_TRUE(reader->read_messages([&](const mcap::MessageView& m) {
    return writer->write(channel_ids[m.channel_id], m.sequence, m.log_time_ns, m.publish_time_ns, m.data).has_value();
  }));
  ASSERT_TRUE(writer->close());
}

// Bad input: a cut file plays every message of its complete chunks (checked on the range images:
// exactly those before the cut chunk, byte for byte) and says what was lost; a flipped byte and a
// schema of another version are refused before anything is played, with the offset or the line.
TEST_F(ReplayTest, ACutFilePlaysToItsCutAndACorruptOrForeignOneIsRefused) {
  // Cut in the middle of the chunk that holds the middle range image.
  std::vector<std::pair<std::uint64_t, std::vector<std::uint8_t>>> images_by_chunk;  // chunk offset, bytes
  std::vector<mcap::ChunkIndex> chunks;
  {
    auto reader = mcap::Reader::open(kRecording);
    ASSERT_TRUE(reader);
    chunks = reader->chunk_indexes();
    std::set<std::uint16_t> image_channels;
    for (const auto& [id, c] : reader->channels()) {
      if (c.topic == dds::topics::kRangeImage.name) image_channels.insert(id);
    }
    ASSERT_TRUE(reader->read_messages(
        [&](const mcap::MessageView& m) {
          const auto* b = reinterpret_cast<const std::uint8_t*>(m.data.data());
          images_by_chunk.emplace_back(m.chunk_offset, std::vector<std::uint8_t>(b, b + m.data.size()));
          return true;
        },
        {image_channels}));
  }
  ASSERT_GE(images_by_chunk.size(), 2u);
  const std::uint64_t cut_offset = images_by_chunk[images_by_chunk.size() / 2].first;
  const auto cut_chunk = *std::find_if(chunks.begin(), chunks.end(),
                                       [&](const mcap::ChunkIndex& c) { return c.chunk_start_offset == cut_offset; });
  std::vector<std::vector<std::uint8_t>> expected;
  for (const auto& [offset, bytes] : images_by_chunk) {
    if (offset < cut_offset) expected.push_back(bytes);
  }
  const fs::path cut = tmp / "cut.mcap";
  fs::copy_file(kRecording, cut);
  fs::resize_file(cut, cut_chunk.chunk_start_offset + cut_chunk.chunk_length / 2);
  auto images = participant.raw_reader(dds::topics::kRangeImage);
  std::string out;
  ASSERT_EQ(replay({cut.string(), "--topics", "vantage/sensor/range_image", "--fast", "--wait-readers", "30"}, out), 0)
      << out;
  EXPECT_NE(out.find(fmt::format("from offset {} lost", cut_chunk.chunk_start_offset)), std::string::npos) << out;
  EXPECT_NE(out.find(fmt::format("{} of {} messages played", expected.size(), expected.size())), std::string::npos) << out;
  const auto live = collect(images, expected.size() + 1, 5s);  // one more would be a message from the cut chunk
  ASSERT_EQ(live.size(), expected.size());
  for (std::size_t i = 0; i < live.size(); ++i) EXPECT_EQ(difference(live[i], expected[i]), "") << "image " << i;

  const fs::path flipped = tmp / "flipped.mcap";
  fs::copy_file(kRecording, flipped);
  {
    std::fstream f(flipped, std::ios::in | std::ios::out | std::ios::binary);
    const auto at = static_cast<std::streamoff>(cut_chunk.chunk_start_offset + cut_chunk.chunk_length / 2);
    f.seekg(at);
    char c = 0;
    f.read(&c, 1);
    c = static_cast<char>(c ^ 0x01);
    f.seekp(at);
    f.write(&c, 1);
  }
  EXPECT_EQ(replay({flipped.string(), "--fast"}, out), 3) << out;
  std::printf("a flipped byte: %s", out.c_str());
  EXPECT_NE(out.find(fmt::format("offset {}", cut_chunk.chunk_start_offset)), std::string::npos) << out;
  EXPECT_EQ(out.find("messages played"), std::string::npos) << "refused before playing: " << out;

  const fs::path foreign = tmp / "foreign.mcap";
  copy_with_schema(kRecording, foreign, "vantage::msg::RangeImage", [](std::string& idl) {
    const auto at = idl.find("double fov_rad;");
    ASSERT_NE(at, std::string::npos);
    idl.replace(at, 6, "float");
  });
  EXPECT_EQ(replay({foreign.string(), "--fast"}, out), 3) << out;
  std::printf("another version's schema: %s", out.c_str());
  EXPECT_NE(out.find("(vantage/sensor/range_image): schema vantage::msg::RangeImage differs from this build's IDL at line"),
            std::string::npos)
      << out;
  EXPECT_NE(out.find("recorded '  float fov_rad;"), std::string::npos) << out;
  // Without that channel it plays.
  EXPECT_EQ(replay({foreign.string(), "--check", "--topics", "vantage/map/delta"}, out), 0) << out;
}

}  // namespace
}  // namespace vantage
