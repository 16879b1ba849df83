// The reference-reader check: a recording written by vantage::mcap with real Vantage messages (every
// top-level type, serialised by the generated PubSubTypes, schemas from vantage::idl::schema_idl) is
// read by the MCAP reference reader (@mcap/core, streamed with CRCs and indexed) and every message
// decoded by Foxglove's OMG IDL parser and CDR reader (check.mjs, run with node); the decoded fields
// must equal what C++ sent. Once per chunk compression.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "support/run_command.hpp"
#include "samples.hpp"
#include "vantage/idl/schemas.hpp"
#include "vantage/mcap/mcap.hpp"

namespace vantage {
namespace {

using json = nlohmann::ordered_json;
using vantage::test::run_command;
using test::samples;

std::string hex(std::span<const std::byte> b) {
  std::string s;
  for (std::byte x : b) s += fmt::format("{:02x}", static_cast<unsigned>(x));
  return s;
}

class ReferenceReader : public ::testing::TestWithParam<mcap::Compression> {};

TEST_P(ReferenceReader, DecodesEveryMessageAsSent) {
  const auto dir = std::filesystem::path(VANTAGE_TEST_OUTPUT_DIR);
  std::filesystem::create_directories(dir);
  const std::string name = std::string("reference_") + (GetParam() == mcap::Compression::kNone ? "none"
                                                        : GetParam() == mcap::Compression::kZstd ? "zstd" : "lz4");
  const auto file = dir / (name + ".mcap");
  const auto sidecar = dir / (name + ".expected.json");

  const auto messages = samples();
  mcap::WriterOptions options;
  options.compression = GetParam();
  options.chunk_size_bytes = 64 * 1024;  // several chunks: the range image alone is 262 KB
  options.profile = "";
  auto writer = mcap::Writer::open(file, options);
  ASSERT_TRUE(writer.has_value()) << writer.error().message;
  json expected = {{"messages", json::array()}, {"metadata", json::array()}, {"attachments", json::array()}};
  std::map<std::string, std::uint16_t> channels;
  for (const auto& s : messages) {
    if (channels.contains(s.topic)) continue;
    const std::string idl = idl::schema_idl(s.schema);
    ASSERT_FALSE(idl.empty()) << s.schema;
    const auto schema = writer->add_schema(s.schema, idl::kSchemaEncoding,
                                           std::as_bytes(std::span(idl.data(), idl.size())));
    channels[s.topic] = writer->add_channel(schema, s.topic, "cdr", {{"role", "test"}});
  }
  const std::map<std::string, std::string> run_info = {{"run_id", "bunny-20251224-101500"}, {"seed", "1"}, {"scene", "bunny"}};
  ASSERT_TRUE(writer->write_metadata("vantage.run", run_info));
  expected["metadata"].push_back({{"name", "vantage.run"}, {"metadata", run_info}});
  const std::string scene = "name: bunny\nobject: bunny.ply\n";
  ASSERT_TRUE(writer->write_attachment("scene.yaml", "application/yaml", 1, 0, std::as_bytes(std::span(scene))));
  expected["attachments"].push_back({{"name", "scene.yaml"}, {"media_type", "application/yaml"}, {"size", scene.size()},
                                     {"data_hex", hex(std::as_bytes(std::span(scene)))}});
  // Each message three times at distinct log times (so the log-time order is the write order).
  std::uint64_t log_time = 1'766'571'300'000'000'000ULL;
  std::uint32_t sequence = 0;
  for (int round = 0; round < 3; ++round) {
    for (const auto& s : messages) {
      log_time += 1'000'003;
      ASSERT_TRUE(writer->write(channels.at(s.topic), sequence, log_time, log_time - 250, s.cdr));
      expected["messages"].push_back({{"topic", s.topic},
                                      {"schema", s.schema},
                                      {"sequence", std::to_string(sequence)},
                                      {"log_time_ns", std::to_string(log_time)},
                                      {"publish_time_ns", std::to_string(log_time - 250)},
                                      {"message", s.exact}});
      ++sequence;
    }
  }
  ASSERT_TRUE(writer->close());
  std::ofstream(sidecar) << expected.dump() << '\n';

  // Our own reader and verify() agree first, and the C++ decoding gives the same JSON.
  ASSERT_TRUE(mcap::verify(file).has_value());
  auto reader = mcap::Reader::open(file);
  ASSERT_TRUE(reader.has_value());
  std::size_t i = 0;
  tools::JsonOptions exact;
  exact.style = tools::JsonStyle::kExact;
  auto n = reader->read_messages([&](const mcap::MessageView& m) {
    const auto& schema = reader->schemas().at(reader->channels().at(m.channel_id).schema_id).name;
    auto decoded = tools::cdr_to_json(schema, m.data, exact);
    EXPECT_TRUE(decoded.has_value());
    if (decoded) {
      EXPECT_EQ(*decoded, expected["messages"][i]["message"]) << "message " << i;
    }
    ++i;
    return true;
  });
  ASSERT_TRUE(n.has_value());
  EXPECT_EQ(*n, messages.size() * 3);

  // The reference readers (node). The check's packages are installed by deploy/install_deps.sh.
  const std::filesystem::path check = VANTAGE_MCAP_REFERENCE_DIR "/check.mjs";
  ASSERT_TRUE(std::filesystem::exists(VANTAGE_MCAP_REFERENCE_DIR "/node_modules/@mcap/core"))
      << "the reference reader is not installed: run deploy/install_deps.sh (npm ci in " VANTAGE_MCAP_REFERENCE_DIR ")";
  const auto [status, output] =
      run_command(fmt::format("'{}' '{}' '{}' '{}' 2>&1", VANTAGE_NODE, check.string(), file.string(), sidecar.string()));
  ASSERT_EQ(status, 0) << output;
  const json result = json::parse(output);
  EXPECT_EQ(result["messages"], messages.size() * 3);
  EXPECT_EQ(result["compared"], messages.size() * 3);
  EXPECT_EQ(result["channels"].size(), messages.size());
  EXPECT_TRUE(result["problems"].empty()) << result["problems"].dump(2);
  // Magic + header + every record + footer: at least one record per message.
  EXPECT_GT(result["streamed_records"].get<int>(), static_cast<int>(messages.size()));
}

INSTANTIATE_TEST_SUITE_P(Compressions, ReferenceReader,
                         ::testing::Values(mcap::Compression::kZstd, mcap::Compression::kLz4, mcap::Compression::kNone),
                         [](const auto& p) {
                           return std::string(p.param == mcap::Compression::kNone ? "none"
                                              : p.param == mcap::Compression::kZstd ? "zstd" : "lz4");
                         });

}  // namespace
}  // namespace vantage
