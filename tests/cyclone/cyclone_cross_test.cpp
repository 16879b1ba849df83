// A second DDS implementation reads what Vantage's Fast DDS writers send: vantage_cyclone_reader
// (Cyclone DDS, types generated from idl/ by Cyclone's idlc, tests/cyclone/cyclone_reader.c) joins
// the test's domain over UDP on loopback (profile vantage.loopback here), and this process publishes
// full 256x256 range images (every REP 117 value, NaN payloads, -0, denormals), map deltas with real
// encoded payloads (one of 1 MB) and service statuses with stages, with the pipeline's own writer
// QoS. The reader prints a digest of every field of each sample it takes (digest.hpp defines the
// same digest for the Fast DDS types); each must equal the digest of what was sent.
#include <chrono>
#include <map>
#include <random>
#include <sstream>
#include <string>

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "digest.hpp"
#include "support/child_process.hpp"
#include "support/test_images.hpp"
#include "vantage/dds/convert.hpp"
#include "vantage/dds/domain.hpp"
#include "vantage/dds/participant.hpp"
#include "vantage/map/map_delta.hpp"

namespace vantage {
namespace {

using namespace std::chrono_literals;
using json = nlohmann::json;

msg::MapDelta map_delta(std::uint64_t base, std::size_t changes) {
  map::MapDelta d;
  d.base_version = base;
  d.new_version = base + 1;
  // Randomly scattered changes compress badly: the payload stays large (fragmented on the wire).
  std::mt19937 rng(static_cast<std::uint32_t>(base + 5));
  std::uniform_int_distribution<std::uint32_t> gap(1, 40);
  std::uint32_t index = 17;
  for (std::size_t i = 0; i < changes; ++i) {
    index += gap(rng);
    d.changes.emplace_back(index, (rng() % 2 == 0) ? map::Occupancy::kOccupied : map::Occupancy::kFree);
  }
  msg::MapDelta m;
  m.header(dds::make_header("cyclone-test", base + 1, "world"));
  m.base_version(d.base_version);
  m.new_version(d.new_version);
  m.grid().origin_m(dds::to_msg(Eigen::Vector3d(-1.28, -1.28, 0.0)));
  m.grid().voxel_m(0.01);
  m.grid().dims({256, 256, 256});
  m.change_count(static_cast<std::uint32_t>(changes));
  m.payload(map::encode(d));
  return m;
}

msg::ServiceStatus status(const std::string& service, msg::ServiceState state, int stages) {
  msg::ServiceStatus s;
  s.header(dds::make_header("cyclone-test", 7, ""));
  s.service(service);
  s.state(state);
  s.detail("integrated scan 7 — 12,345 voxels changed (détail UTF-8)");
  s.last_sequence(7);
  s.map_version(8);
  s.model_version(5);
  s.processed_count(1ULL << 40);
  s.rejected_count(3);
  s.unmatched_inputs(1);
  for (const char* topic : {"vantage/map/delta", "vantage/map/snapshot"}) {
    msg::OutputMatch o;
    o.topic(topic);
    o.matched_readers(static_cast<std::uint32_t>(stages) + 2);
    s.outputs().push_back(o);
  }
  for (int i = 0; i < stages; ++i) {
    msg::StageTiming t;
    t.stage("stage_" + std::to_string(i));
    t.last_s(0.001 * (i + 1));
    t.mean_s(-0.0);
    t.max_s(1e300);
    t.count(static_cast<std::uint64_t>(i) * 1'000'000'007ULL);
    s.stages().push_back(t);
  }
  return s;
}

TEST(CycloneDds, ReceivesRangeImagesMapDeltasAndStatusesAsSent) {
  const int domain = dds::test_domain_id();
  dds::testing::ChildProcess cyclone(VANTAGE_CYCLONE_READER, {"--domain", std::to_string(domain), "--range-images", "3",
                                                              "--map-deltas", "3", "--statuses", "3", "--timeout-s", "60"});
  ASSERT_TRUE(cyclone.wait_for_output("ready", 20s)) << cyclone.output();

  dds::Participant participant(
      dds::ParticipantOptions().with_name("fastdds-sender").with_domain(domain).with_profile("vantage.loopback"));
  auto images = participant.writer(dds::topics::kRangeImage);
  auto deltas = participant.writer(dds::topics::kMapDelta);
  auto statuses = participant.writer(dds::topics::kStatus);
  // Range images are volatile: sent only once the Cyclone reader is matched. Deltas and statuses
  // are durable: a late match still gets them, but waiting keeps the test's timing simple.
  ASSERT_TRUE(images.wait_for_matched(1, 30s)) << "Cyclone's reader never matched:\n" << cyclone.output();
  ASSERT_TRUE(deltas.wait_for_matched(1, 30s)) << cyclone.output();
  ASSERT_TRUE(statuses.wait_for_matched(1, 30s)) << cyclone.output();

  std::map<std::string, std::string> sent;  // "topic sequence" -> digest
  for (std::uint64_t seq = 1; seq <= 3; ++seq) {
    const msg::RangeImage image = dds::testing::pattern_image(static_cast<std::uint32_t>(40 + seq), seq);
    sent[fmt::format("vantage/sensor/range_image {}", seq)] = test::digest(image);
    ASSERT_TRUE(images.write(image));
  }
  const std::size_t changes[] = {10, 20'000, 400'000};
  for (std::uint64_t v = 0; v < 3; ++v) {
    const msg::MapDelta delta = map_delta(v, changes[v]);
    sent[fmt::format("vantage/map/delta {}", v + 1)] = test::digest(delta);
    ASSERT_TRUE(deltas.write(delta));
  }
  const char* services[] = {"mapping", "nbv", "motion"};
  for (int i = 0; i < 3; ++i) {
    const msg::ServiceStatus s = status(services[i], static_cast<msg::ServiceState>(i + 1), i * 5);
    sent[fmt::format("vantage/status {}", services[i])] = test::digest(s);
    ASSERT_TRUE(statuses.write(s));
  }
  EXPECT_TRUE(images.wait_for_acknowledgments(30s));
  EXPECT_TRUE(deltas.wait_for_acknowledgments(30s));
  EXPECT_TRUE(statuses.wait_for_acknowledgments(30s));

  const int code = cyclone.wait(std::chrono::milliseconds(70'000));
  ASSERT_EQ(code, 0) << cyclone.output();
  std::map<std::string, std::string> received;
  std::istringstream lines(cyclone.output());
  std::size_t payload_bytes = 0;
  for (std::string line; std::getline(lines, line);) {
    if (line.empty() || line[0] != '{') continue;
    const json j = json::parse(line);
    const std::string topic = j.at("topic");
    const std::string id = topic == "vantage/status" ? j.at("service").get<std::string>()
                                                     : std::to_string(j.at("sequence").get<std::uint64_t>());
    EXPECT_FALSE(received.contains(topic + " " + id)) << "received twice: " << line;
    received[topic + " " + id] = j.at("digest");
    if (topic == "vantage/sensor/range_image") {
      EXPECT_EQ(j.at("values"), 256 * 256) << line;
    }
    if (topic == "vantage/map/delta") payload_bytes = std::max<std::size_t>(payload_bytes, j.at("payload_bytes"));
  }
  EXPECT_EQ(received, sent) << cyclone.output();
  EXPECT_GT(payload_bytes, 100'000u) << "the largest delta should need many fragments";
}

}  // namespace
}  // namespace vantage
