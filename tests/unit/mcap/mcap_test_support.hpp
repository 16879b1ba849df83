#pragma once
// Shared by the MCAP unit tests: a temporary folder, a deterministic test recording and its
// ground truth, and whole-file byte helpers.

#include <unistd.h>

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "vantage/mcap/mcap.hpp"

namespace vantage::mcap::test {

inline std::filesystem::path temp_dir(const std::string& name) {
  auto dir = std::filesystem::temp_directory_path() / ("vantage_mcap_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  return dir;
}

inline std::vector<std::byte> read_bytes(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::vector<char> c((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::vector<std::byte> out(c.size());
  std::memcpy(out.data(), c.data(), c.size());
  return out;
}

inline void write_bytes(const std::filesystem::path& path, std::span<const std::byte> bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
}

inline std::span<const std::byte> as_bytes(std::string_view s) {
  return {reinterpret_cast<const std::byte*>(s.data()), s.size()};
}

struct WrittenMessage {
  std::uint16_t channel_id = 0;
  std::uint32_t sequence = 0;
  std::uint64_t log_time_ns = 0;
  std::uint64_t publish_time_ns = 0;
  std::vector<std::byte> data;
};

struct ReadMessage : WrittenMessage {
  std::uint64_t chunk_offset = 0;
};

/// What a test recording holds, to compare a read against.
struct Recording {
  std::vector<Schema> schemas;
  std::vector<Channel> channels;
  std::vector<WrittenMessage> messages;  // in write order
  std::vector<Metadata> metadata;
  std::vector<Attachment> attachments;
};

/// A recording with 2 schemas, 3 channels, `count` messages (sizes 0 to ~3 KB, one of 70 KB: larger
/// than a chunk), log times that go back and forth between channels, 2 metadata records and 2
/// attachments (one empty), written with small chunks so there are many.
inline Recording write_recording(const std::filesystem::path& path, Compression compression, int count = 400,
                                 std::size_t chunk_size = 16 * 1024, std::uint32_t seed = 7) {
  Recording rec;
  WriterOptions options;
  options.compression = compression;
  options.chunk_size_bytes = chunk_size;
  options.profile = "x-vantage-test";
  auto writer = Writer::open(path, options);
  EXPECT_TRUE(writer.has_value()) << (writer ? "" : writer.error().message);
  const std::string idl_a = "module m { struct A { long x; }; };";
  const std::string idl_b = "module m { struct B { string s; }; };";
  const std::uint16_t sa = writer->add_schema("m::A", "omgidl", as_bytes(idl_a));
  const std::uint16_t sb = writer->add_schema("m::B", "omgidl", as_bytes(idl_b));
  rec.schemas.push_back({sa, "m::A", "omgidl", {as_bytes(idl_a).begin(), as_bytes(idl_a).end()}});
  rec.schemas.push_back({sb, "m::B", "omgidl", {as_bytes(idl_b).begin(), as_bytes(idl_b).end()}});
  const std::map<std::string, std::string> qos = {{"durability", "transient_local"}, {"reliability", "reliable"}};
  rec.channels.push_back({writer->add_channel(sa, "a/one", "cdr", qos), sa, "a/one", "cdr", qos});
  rec.channels.push_back({writer->add_channel(sb, "b/two", "cdr"), sb, "b/two", "cdr", {}});
  rec.channels.push_back({writer->add_channel(0, "raw", "application/octet-stream"), 0, "raw", "application/octet-stream", {}});

  EXPECT_TRUE(writer->write_metadata("run", {{"run_id", "r1"}, {"seed", "7"}}));
  std::vector<std::byte> scene(1234);
  for (std::size_t i = 0; i < scene.size(); ++i) scene[i] = std::byte(i * 31 % 251);
  EXPECT_TRUE(writer->write_attachment("scene.yaml", "application/yaml", 5, 3, scene));
  rec.metadata.push_back({"run", {{"run_id", "r1"}, {"seed", "7"}}});
  rec.attachments.push_back({5, 3, "scene.yaml", "application/yaml", scene});

  std::mt19937 rng(seed);
  std::uint64_t t = 1'000'000'000;
  for (int i = 0; i < count; ++i) {
    WrittenMessage m;
    m.channel_id = rec.channels[static_cast<std::size_t>(rng() % 3)].id;
    m.sequence = static_cast<std::uint32_t>(i);
    t += rng() % 1000;
    // Channels lag each other: log times are not monotonic in write order.
    m.log_time_ns = t - (m.channel_id == 1 ? 2500 : 0) - (rng() % 4 == 0 ? 400 : 0);
    m.publish_time_ns = m.log_time_ns - 17;
    std::size_t size = rng() % 3000;
    if (i % 97 == 5) size = 0;
    if (i == count / 2) size = 70'000;
    m.data.resize(size);
    for (auto& b : m.data) b = std::byte(rng() & 0xFF);
    EXPECT_TRUE(writer->write(m.channel_id, m.sequence, m.log_time_ns, m.publish_time_ns, m.data));
    if (i == count / 3) {
      EXPECT_TRUE(writer->flush());
    }
    rec.messages.push_back(std::move(m));
  }
  EXPECT_TRUE(writer->write_metadata("end", {{"ok", "yes"}}));
  rec.metadata.push_back({"end", {{"ok", "yes"}}});
  EXPECT_TRUE(writer->write_attachment("empty.bin", "application/octet-stream", 9, 0, {}));
  rec.attachments.push_back({9, 0, "empty.bin", "application/octet-stream", {}});
  auto closed = writer->close();
  EXPECT_TRUE(closed.has_value()) << (closed ? "" : closed.error().message);
  return rec;
}

/// The messages in the order a reader must give them: log time, then write order.
inline std::vector<WrittenMessage> log_time_order(std::vector<WrittenMessage> messages) {
  std::stable_sort(messages.begin(), messages.end(),
                   [](const auto& a, const auto& b) { return a.log_time_ns < b.log_time_ns; });
  return messages;
}

inline Expected<std::vector<ReadMessage>> read_all(const Reader& reader, const ReadOptions& options = {}) {
  std::vector<ReadMessage> out;
  auto n = reader.read_messages(
      [&](const MessageView& v) {
        ReadMessage m;
        m.channel_id = v.channel_id;
        m.sequence = v.sequence;
        m.log_time_ns = v.log_time_ns;
        m.publish_time_ns = v.publish_time_ns;
        m.data.assign(v.data.begin(), v.data.end());
        m.chunk_offset = v.chunk_offset;
        out.push_back(std::move(m));
        return true;
      },
      options);
  if (!n) return std::unexpected(n.error());
  EXPECT_EQ(*n, out.size());
  return out;
}

inline void expect_same(const std::vector<WrittenMessage>& want, const std::vector<ReadMessage>& got) {
  ASSERT_EQ(want.size(), got.size());
  for (std::size_t i = 0; i < want.size(); ++i) {
    SCOPED_TRACE("message " + std::to_string(i));
    EXPECT_EQ(want[i].channel_id, got[i].channel_id);
    EXPECT_EQ(want[i].sequence, got[i].sequence);
    EXPECT_EQ(want[i].log_time_ns, got[i].log_time_ns);
    EXPECT_EQ(want[i].publish_time_ns, got[i].publish_time_ns);
    EXPECT_TRUE(want[i].data == got[i].data);
  }
}

}  // namespace vantage::mcap::test
