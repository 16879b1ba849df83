// The MCAP writer and reader: round trips with every compression, the indexes against the data,
// CRC and length checks, recovery of truncated files, and input that must never crash the reader.
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstring>
#include <set>

#include "mcap_test_support.hpp"

namespace vantage::mcap {
namespace {

using test::as_bytes;
using test::read_bytes;
using test::write_bytes;

class RoundTrip : public ::testing::TestWithParam<Compression> {};

TEST_P(RoundTrip, EveryRecordComesBackExactly) {
  const auto dir = test::temp_dir("roundtrip");
  const auto path = dir / "rt.mcap";
  const test::Recording rec = test::write_recording(path, GetParam());

  auto reader = Reader::open(path);
  ASSERT_TRUE(reader.has_value()) << reader.error().message;
  EXPECT_TRUE(reader->info().indexed);
  EXPECT_FALSE(reader->info().truncated);
  EXPECT_EQ(reader->header().profile, "x-vantage-test");
  EXPECT_EQ(reader->header().library, "vantage");

  ASSERT_EQ(reader->schemas().size(), rec.schemas.size());
  for (const Schema& s : rec.schemas) {
    const Schema& got = reader->schemas().at(s.id);
    EXPECT_EQ(got.name, s.name);
    EXPECT_EQ(got.encoding, s.encoding);
    EXPECT_TRUE(got.data == s.data);
  }
  ASSERT_EQ(reader->channels().size(), rec.channels.size());
  for (const Channel& c : rec.channels) {
    const Channel& got = reader->channels().at(c.id);
    EXPECT_EQ(got.topic, c.topic);
    EXPECT_EQ(got.schema_id, c.schema_id);
    EXPECT_EQ(got.message_encoding, c.message_encoding);
    EXPECT_EQ(got.metadata, c.metadata);
  }

  // Statistics: exact counts.
  ASSERT_TRUE(reader->has_statistics_record());
  const Statistics& st = reader->statistics();
  EXPECT_EQ(st.message_count, rec.messages.size());
  EXPECT_EQ(st.schema_count, 2);
  EXPECT_EQ(st.channel_count, 3u);
  EXPECT_EQ(st.attachment_count, 2u);
  EXPECT_EQ(st.metadata_count, 2u);
  EXPECT_EQ(st.chunk_count, reader->chunk_indexes().size());
  EXPECT_GT(st.chunk_count, 20u);  // 16 KB chunks over ~600 KB of messages
  std::map<std::uint16_t, std::uint64_t> per_channel;
  std::uint64_t lo = UINT64_MAX, hi = 0;
  for (const auto& m : rec.messages) {
    ++per_channel[m.channel_id];
    lo = std::min(lo, m.log_time_ns);
    hi = std::max(hi, m.log_time_ns);
  }
  EXPECT_EQ(st.channel_message_counts, per_channel);
  EXPECT_EQ(st.message_start_time_ns, lo);
  EXPECT_EQ(st.message_end_time_ns, hi);
  for (const ChunkIndex& c : reader->chunk_indexes()) {
    EXPECT_EQ(c.compression, compression_name(GetParam()));
  }

  // Messages: every byte, in log-time order.
  auto messages = test::read_all(*reader);
  ASSERT_TRUE(messages.has_value()) << messages.error().message;
  test::expect_same(test::log_time_order(rec.messages), *messages);

  // Metadata and attachments.
  auto metadata = reader->read_all_metadata();
  ASSERT_TRUE(metadata.has_value()) << metadata.error().message;
  ASSERT_EQ(metadata->size(), rec.metadata.size());
  for (std::size_t i = 0; i < rec.metadata.size(); ++i) {
    EXPECT_EQ((*metadata)[i].name, rec.metadata[i].name);
    EXPECT_EQ((*metadata)[i].metadata, rec.metadata[i].metadata);
  }
  ASSERT_EQ(reader->attachment_indexes().size(), rec.attachments.size());
  for (std::size_t i = 0; i < rec.attachments.size(); ++i) {
    auto a = reader->read_attachment(reader->attachment_indexes()[i]);
    ASSERT_TRUE(a.has_value()) << a.error().message;
    EXPECT_EQ(a->name, rec.attachments[i].name);
    EXPECT_EQ(a->media_type, rec.attachments[i].media_type);
    EXPECT_EQ(a->log_time_ns, rec.attachments[i].log_time_ns);
    EXPECT_EQ(a->create_time_ns, rec.attachments[i].create_time_ns);
    EXPECT_TRUE(a->data == rec.attachments[i].data);
  }

  // The streamed check passes and counts the same.
  std::uint64_t streamed = 0;
  VerifyOptions vo;
  vo.on_message = [&](const MessageView&) { return ++streamed, true; };
  auto report = verify(path, vo);
  ASSERT_TRUE(report.has_value()) << report.error().message;
  EXPECT_EQ(report->messages, rec.messages.size());
  EXPECT_EQ(streamed, rec.messages.size());
  EXPECT_EQ(report->chunks, st.chunk_count);
  EXPECT_EQ(report->messages_by_channel, per_channel);
  EXPECT_TRUE(report->has_summary);
  EXPECT_FALSE(report->truncated);
  EXPECT_EQ(report->records_by_opcode.at(static_cast<std::uint8_t>(Opcode::kMessage)), rec.messages.size());
  std::filesystem::remove_all(dir);
}

INSTANTIATE_TEST_SUITE_P(Compressions, RoundTrip, ::testing::Values(Compression::kNone, Compression::kZstd, Compression::kLz4),
                         [](const auto& p) {
                           return std::string(p.param == Compression::kNone ? "none"
                                              : p.param == Compression::kZstd ? "zstd" : "lz4");
                         });

TEST(Mcap, FiltersByChannelAndTime) {
  const auto dir = test::temp_dir("filter");
  const auto path = dir / "f.mcap";
  const test::Recording rec = test::write_recording(path, Compression::kZstd);
  auto reader = Reader::open(path);
  ASSERT_TRUE(reader.has_value());
  const auto all = test::log_time_order(rec.messages);
  const std::uint64_t t0 = all[all.size() / 4].log_time_ns;
  const std::uint64_t t1 = all[all.size() / 2].log_time_ns;
  ReadOptions options;
  options.channels = {1};
  options.start_ns = t0;
  options.end_ns = t1;
  std::vector<test::WrittenMessage> want;
  for (const auto& m : all) {
    if (m.channel_id == 1 && m.log_time_ns >= t0 && m.log_time_ns <= t1) want.push_back(m);
  }
  ASSERT_GT(want.size(), 10u);
  auto got = test::read_all(*reader, options);
  ASSERT_TRUE(got.has_value());
  test::expect_same(want, *got);

  // Stopping early: the callback's false ends the read.
  std::uint64_t seen = 0;
  auto n = reader->read_messages([&](const MessageView&) { return ++seen < 5; });
  ASSERT_TRUE(n.has_value());
  EXPECT_EQ(*n, 5u);
  std::filesystem::remove_all(dir);
}

TEST(Mcap, IndexesMatchTheChunks) {
  const auto dir = test::temp_dir("index");
  const auto path = dir / "i.mcap";
  const test::Recording rec = test::write_recording(path, Compression::kLz4);
  auto reader = Reader::open(path);
  ASSERT_TRUE(reader.has_value());
  auto messages = test::read_all(*reader);
  ASSERT_TRUE(messages.has_value());
  const auto bytes = read_bytes(path);
  std::map<std::uint64_t, std::pair<std::uint64_t, std::uint64_t>> span_by_chunk;  // observed log-time range
  std::map<std::uint64_t, std::set<std::uint16_t>> channels_by_chunk;
  for (const auto& m : *messages) {
    auto [it, added] = span_by_chunk.try_emplace(m.chunk_offset, m.log_time_ns, m.log_time_ns);
    it->second.first = std::min(it->second.first, m.log_time_ns);
    it->second.second = std::max(it->second.second, m.log_time_ns);
    channels_by_chunk[m.chunk_offset].insert(m.channel_id);
  }
  std::uint64_t previous_end = 0;
  for (const ChunkIndex& c : reader->chunk_indexes()) {
    // Each chunk index points at a Chunk record, and its message indexes at MessageIndex records.
    ASSERT_LT(c.chunk_start_offset + c.chunk_length, bytes.size());
    EXPECT_EQ(bytes[c.chunk_start_offset], std::byte{0x06});
    EXPECT_GE(c.chunk_start_offset, previous_end);
    previous_end = c.chunk_start_offset + c.chunk_length;
    ASSERT_TRUE(span_by_chunk.contains(c.chunk_start_offset));
    EXPECT_EQ(span_by_chunk[c.chunk_start_offset].first, c.message_start_time_ns);
    EXPECT_EQ(span_by_chunk[c.chunk_start_offset].second, c.message_end_time_ns);
    std::set<std::uint16_t> indexed;
    std::uint64_t index_bytes = 0;
    for (const auto& [channel, offset] : c.message_index_offsets) {
      indexed.insert(channel);
      EXPECT_EQ(bytes[offset], std::byte{0x07});
      std::uint64_t length = 0;
      std::memcpy(&length, bytes.data() + offset + 1, 8);
      index_bytes += 9 + length;
      std::uint16_t id = 0;
      std::memcpy(&id, bytes.data() + offset + 9, 2);
      EXPECT_EQ(id, channel);
    }
    EXPECT_EQ(indexed, channels_by_chunk[c.chunk_start_offset]);
    EXPECT_EQ(index_bytes, c.message_index_length);
  }
  EXPECT_EQ(span_by_chunk.size(), reader->chunk_indexes().size());
  std::filesystem::remove_all(dir);
}

/// A copy of `bytes` with byte `at` flipped.
std::vector<std::byte> flipped(std::vector<std::byte> bytes, std::size_t at) {
  bytes[at] ^= std::byte{0x5A};
  return bytes;
}

TEST(Mcap, AFlippedByteInAChunkIsAnErrorNamingTheChunk) {
  const auto dir = test::temp_dir("crc_chunk");
  for (Compression c : {Compression::kNone, Compression::kZstd, Compression::kLz4}) {
    SCOPED_TRACE(std::string(compression_name(c)));
    const auto path = dir / "good.mcap";
    test::write_recording(path, c);
    auto good = Reader::open(path);
    ASSERT_TRUE(good.has_value());
    const ChunkIndex chunk = good->chunk_indexes()[3];
    const auto bad_path = dir / "bad.mcap";
    // A byte in the chunk's records, past its header.
    write_bytes(bad_path, flipped(read_bytes(path), chunk.chunk_start_offset + chunk.chunk_length - 40));
    auto reader = Reader::open(bad_path);
    ASSERT_TRUE(reader.has_value()) << reader.error().message;  // the summary is intact
    std::uint64_t before = 0;
    std::uint64_t last_time = 0;
    bool ordered = true;
    auto n = reader->read_messages([&](const MessageView& v) {
      ordered = ordered && v.log_time_ns >= last_time;
      last_time = v.log_time_ns;
      ++before;
      return true;
    });
    ASSERT_FALSE(n.has_value());
    EXPECT_TRUE(ordered);
    const std::string where = "offset " + std::to_string(chunk.chunk_start_offset);
    EXPECT_NE(n.error().message.find(where), std::string::npos) << n.error().message;
    EXPECT_NE(n.error().message.find("bad.mcap"), std::string::npos) << n.error().message;
    auto v = verify(bad_path);
    ASSERT_FALSE(v.has_value());
    EXPECT_NE(v.error().message.find(where), std::string::npos) << v.error().message;
  }
  std::filesystem::remove_all(dir);
}

TEST(Mcap, AFlippedByteInTheSummaryIsAnError) {
  const auto dir = test::temp_dir("crc_summary");
  const auto path = dir / "good.mcap";
  test::write_recording(path, Compression::kZstd);
  const auto bytes = read_bytes(path);
  std::uint64_t summary_start = 0;
  std::memcpy(&summary_start, bytes.data() + bytes.size() - 8 - 20, 8);
  // Every 7th byte of the summary and summary offsets (not the footer: its own test below).
  int checked = 0;
  for (std::size_t at = summary_start; at < bytes.size() - 8 - 29; at += 7) {
    const auto bad_path = dir / "bad.mcap";
    write_bytes(bad_path, flipped(bytes, at));
    auto reader = Reader::open(bad_path);
    ASSERT_FALSE(reader.has_value()) << "flip at " << at;
    EXPECT_NE(reader.error().message.find("summary CRC mismatch"), std::string::npos) << reader.error().message;
    EXPECT_NE(reader.error().message.find("offset " + std::to_string(summary_start)), std::string::npos);
    EXPECT_FALSE(verify(bad_path).has_value()) << "flip at " << at;
    ++checked;
  }
  EXPECT_GT(checked, 50);
  // The footer's fields and the trailing magic.
  for (std::size_t at = bytes.size() - 29; at < bytes.size(); ++at) {
    const auto bad_path = dir / "bad.mcap";
    write_bytes(bad_path, flipped(bytes, at));
    EXPECT_FALSE(Reader::open(bad_path).has_value()) << "flip at " << at;
    EXPECT_FALSE(verify(bad_path).has_value()) << "flip at " << at;
  }
  std::filesystem::remove_all(dir);
}

TEST(Mcap, VerifyFindsAnyFlippedByte) {
  // Every record outside chunks is covered by the data section CRC, chunks by their own CRC.
  const auto dir = test::temp_dir("crc_any");
  const auto path = dir / "good.mcap";
  test::write_recording(path, Compression::kNone, 60, 4096);
  const auto bytes = read_bytes(path);
  for (std::size_t at = 0; at < bytes.size(); at += 31) {
    const auto bad_path = dir / "bad.mcap";
    write_bytes(bad_path, flipped(bytes, at));
    auto v = verify(bad_path);
    EXPECT_FALSE(v.has_value()) << "flip at " << at;
    if (!v) {
      EXPECT_NE(v.error().message.find("offset"), std::string::npos) << v.error().message;
    }
  }
  std::filesystem::remove_all(dir);
}

TEST(Mcap, AttachmentCrcIsChecked) {
  const auto dir = test::temp_dir("crc_attachment");
  const auto path = dir / "good.mcap";
  test::write_recording(path, Compression::kZstd);
  auto good = Reader::open(path);
  ASSERT_TRUE(good.has_value());
  const AttachmentIndex index = good->attachment_indexes()[0];
  const auto bad_path = dir / "bad.mcap";
  write_bytes(bad_path, flipped(read_bytes(path), index.offset + index.length - 100));  // in its data
  auto reader = Reader::open(bad_path);
  ASSERT_TRUE(reader.has_value());
  auto a = reader->read_attachment(reader->attachment_indexes()[0]);
  ASSERT_FALSE(a.has_value());
  EXPECT_NE(a.error().message.find("CRC mismatch"), std::string::npos) << a.error().message;
  EXPECT_NE(a.error().message.find("offset " + std::to_string(index.offset)), std::string::npos) << a.error().message;
  std::filesystem::remove_all(dir);
}

TEST(Mcap, TruncatedFilesGiveBackExactlyTheCompleteChunks) {
  const auto dir = test::temp_dir("truncated");
  const auto path = dir / "full.mcap";
  test::write_recording(path, Compression::kZstd, 300, 8 * 1024);
  const auto bytes = read_bytes(path);
  auto full = Reader::open(path);
  ASSERT_TRUE(full.has_value());
  auto all = test::read_all(*full);
  ASSERT_TRUE(all.has_value());
  std::map<std::uint64_t, std::uint64_t> chunk_end;
  for (const ChunkIndex& c : full->chunk_indexes()) chunk_end[c.chunk_start_offset] = c.chunk_start_offset + c.chunk_length;
  std::uint64_t summary_start = 0;
  std::memcpy(&summary_start, bytes.data() + bytes.size() - 8 - 20, 8);

  // Cut offsets: a stride over the whole file, and around every chunk's end.
  std::set<std::size_t> cuts;
  for (std::size_t at = 0; at < bytes.size(); at += 1009) cuts.insert(at);
  for (const auto& [start, end] : chunk_end) {
    for (std::size_t d : {0, 1, 9}) {
      cuts.insert(end - d);
      cuts.insert(end + d);
    }
  }
  cuts.insert(bytes.size() - 1);
  int recovered_files = 0;
  for (std::size_t cut : cuts) {
    if (cut >= bytes.size()) continue;
    SCOPED_TRACE("cut at " + std::to_string(cut));
    const auto cut_path = dir / "cut.mcap";
    write_bytes(cut_path, std::span(bytes).first(cut));
    auto reader = Reader::open(cut_path);
    if (cut < 8) {
      EXPECT_FALSE(reader.has_value());
      continue;
    }
    ASSERT_TRUE(reader.has_value()) << reader.error().message;
    EXPECT_TRUE(reader->info().truncated);
    EXPECT_FALSE(reader->info().indexed);
    EXPECT_EQ(reader->info().valid_end + reader->info().lost_bytes, cut);
    EXPECT_LE(reader->info().valid_end, cut);
    EXPECT_FALSE(reader->info().reason.empty());
    std::vector<test::ReadMessage> want;
    for (const auto& m : *all) {
      if (chunk_end.at(m.chunk_offset) <= cut) want.push_back(m);
    }
    auto got = test::read_all(*reader);
    ASSERT_TRUE(got.has_value()) << got.error().message;
    ASSERT_EQ(got->size(), want.size());
    for (std::size_t i = 0; i < want.size(); ++i) {
      EXPECT_EQ((*got)[i].sequence, want[i].sequence);
      EXPECT_EQ((*got)[i].log_time_ns, want[i].log_time_ns);
      EXPECT_TRUE((*got)[i].data == want[i].data);
    }
    EXPECT_EQ(reader->statistics().message_count, want.size());
    // A cut inside a chunk names it as the lost record.
    for (const auto& [start, end] : chunk_end) {
      if (cut > start && cut < end) {
        ASSERT_TRUE(reader->info().lost_record_opcode.has_value());
        EXPECT_EQ(*reader->info().lost_record_opcode, static_cast<std::uint8_t>(Opcode::kChunk));
        EXPECT_EQ(reader->info().valid_end, start);
      }
    }
    if (cut >= summary_start) {
      EXPECT_EQ(got->size(), all->size());
      EXPECT_EQ(reader->schemas().size(), 2u);
      EXPECT_EQ(reader->channels().size(), 3u);
    }
    // verify() refuses a truncated file unless told to report it.
    auto strict = verify(cut_path);
    ASSERT_FALSE(strict.has_value());
    EXPECT_NE(strict.error().message.find("truncated"), std::string::npos) << strict.error().message;
    VerifyOptions lenient;
    lenient.allow_truncated = true;
    auto report = verify(cut_path, lenient);
    ASSERT_TRUE(report.has_value()) << report.error().message;
    EXPECT_TRUE(report->truncated);
    EXPECT_EQ(report->messages, want.size());
    ++recovered_files;
  }
  EXPECT_GT(recovered_files, 100);
  std::printf("%d cut files recovered\n", recovered_files);
  std::filesystem::remove_all(dir);
}

TEST(Mcap, AZeroFilledTailIsTruncation) {
  // After a power cut the file may have grown with blocks of zeros where the data never landed.
  const auto dir = test::temp_dir("zeros");
  const auto path = dir / "full.mcap";
  test::write_recording(path, Compression::kLz4, 200, 8 * 1024);
  auto full = Reader::open(path);
  ASSERT_TRUE(full.has_value());
  const ChunkIndex c = full->chunk_indexes()[5];
  auto bytes = read_bytes(path);
  bytes.resize(c.chunk_start_offset);
  bytes.resize(bytes.size() + 8192, std::byte{0});
  write_bytes(dir / "zeros.mcap", bytes);
  auto reader = Reader::open(dir / "zeros.mcap");
  ASSERT_TRUE(reader.has_value()) << reader.error().message;
  EXPECT_TRUE(reader->info().truncated);
  EXPECT_EQ(reader->info().valid_end, c.chunk_start_offset);
  EXPECT_EQ(reader->info().lost_bytes, 8192u);
  EXPECT_NE(reader->info().reason.find("zeros"), std::string::npos) << reader->info().reason;
  auto got = test::read_all(*reader);
  ASSERT_TRUE(got.has_value());
  std::uint64_t want = 0;
  auto all = test::read_all(*full);
  for (const auto& m : *all) want += m.chunk_offset < c.chunk_start_offset;
  EXPECT_EQ(got->size(), want);
  std::filesystem::remove_all(dir);
}

TEST(Mcap, KillNineLeavesEveryFlushedMessage) {
  const auto dir = test::temp_dir("kill9");
  const auto path = dir / "killed.mcap";
  int pipe_fds[2];
  ASSERT_EQ(::pipe(pipe_fds), 0);
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    // The child records until killed; after every flush it tells the parent how many messages it
    // has flushed.
    ::close(pipe_fds[0]);
    WriterOptions options;
    options.chunk_size_bytes = 1 << 30;  // only flush() writes chunks
    auto writer = Writer::open(path, options);
    if (!writer) ::_exit(2);
    const std::uint16_t ch = writer->add_channel(writer->add_schema("s", "omgidl", as_bytes("x")), "t", "cdr");
    std::vector<std::byte> payload(500);
    for (std::uint32_t i = 0;; ++i) {
      std::memcpy(payload.data(), &i, 4);
      if (!writer->write(ch, i, 1000 + i, 1000 + i, payload)) ::_exit(3);
      if (i % 50 == 49) {
        if (!writer->flush()) ::_exit(4);
        const std::uint32_t flushed = i + 1;
        if (::write(pipe_fds[1], &flushed, 4) != 4) ::_exit(5);
      }
    }
  }
  ::close(pipe_fds[1]);
  std::uint32_t flushed = 0;
  for (int reports = 0; reports < 10; ++reports) ASSERT_EQ(::read(pipe_fds[0], &flushed, 4), 4);
  ::kill(child, SIGKILL);
  int status = 0;
  ::waitpid(child, &status, 0);
  ::close(pipe_fds[0]);
  ASSERT_TRUE(WIFSIGNALED(status));

  auto reader = Reader::open(path);
  ASSERT_TRUE(reader.has_value()) << reader.error().message;
  EXPECT_FALSE(reader->info().indexed);
  std::uint32_t expect = 0;
  bool in_order = true;
  auto n = reader->read_messages([&](const MessageView& v) {
    std::uint32_t i = 0;
    std::memcpy(&i, v.data.data(), 4);
    in_order = in_order && v.sequence == expect && i == expect;
    ++expect;
    return true;
  });
  ASSERT_TRUE(n.has_value()) << n.error().message;
  EXPECT_TRUE(in_order);
  // Everything flushed before the last report is there, in whole chunks of 50.
  EXPECT_GE(*n, flushed);
  EXPECT_EQ(*n % 50, 0u);
  std::filesystem::remove_all(dir);
}

TEST(Mcap, BadInputNeverCrashesNorAllocatesFromALength) {
  const auto dir = test::temp_dir("garbage");
  const auto path = dir / "g.mcap";
  // A file shorter than the magic, or with another one, is refused at open, naming the offset.
  auto expect_refused = [&](std::span<const std::byte> bytes, std::string_view reason) {
    write_bytes(path, bytes);
    auto r = Reader::open(path);
    ASSERT_FALSE(r.has_value()) << reason;
    EXPECT_NE(r.error().message.find("offset"), std::string::npos) << r.error().message;
    EXPECT_FALSE(verify(path).has_value()) << reason;
  };
  expect_refused({}, "empty");
  const auto magic = std::span(reinterpret_cast<const std::byte*>(kMagic), 8);
  expect_refused(magic.first(5), "short magic");
  std::vector<std::byte> wrong(magic.begin(), magic.end());
  wrong[1] = std::byte{'X'};
  expect_refused(wrong, "wrong magic");

  // Records whose lengths claim far more than the file holds.
  auto record = [](std::uint8_t op, std::uint64_t length, std::span<const std::byte> body) {
    std::vector<std::byte> out(9 + body.size());
    out[0] = std::byte{op};
    std::memcpy(out.data() + 1, &length, 8);
    if (!body.empty()) std::memcpy(out.data() + 9, body.data(), body.size());
    return out;
  };
  std::vector<std::byte> start(magic.begin(), magic.end());
  const std::byte empty_header[8] = {};
  auto h = record(0x01, 8, empty_header);
  start.insert(start.end(), h.begin(), h.end());
  for (std::uint64_t huge : {std::uint64_t{1} << 62, ~std::uint64_t{0}, std::uint64_t{1} << 33}) {
    auto file = start;
    auto r = record(0x06, huge, {});
    file.insert(file.end(), r.begin(), r.end());
    write_bytes(path, file);
    auto reader = Reader::open(path);
    ASSERT_TRUE(reader.has_value());
    EXPECT_TRUE(reader->info().truncated);  // a length past the end reads as a cut file
  }
  // A complete chunk that claims a 1 TB uncompressed size, and a zstd one that lies about its size.
  for (const char* compression : {"", "zstd", "lz4"}) {
    std::vector<std::byte> body;
    auto put64 = [&](std::uint64_t v) {
      const auto* p = reinterpret_cast<const std::byte*>(&v);
      body.insert(body.end(), p, p + 8);
    };
    put64(1);
    put64(2);
    put64(std::uint64_t{1} << 40);
    body.resize(body.size() + 4);
    const std::uint32_t n = static_cast<std::uint32_t>(std::strlen(compression));
    body.insert(body.end(), reinterpret_cast<const std::byte*>(&n), reinterpret_cast<const std::byte*>(&n) + 4);
    body.insert(body.end(), reinterpret_cast<const std::byte*>(compression),
                reinterpret_cast<const std::byte*>(compression) + n);
    put64(16);
    body.resize(body.size() + 16, std::byte{0x28});
    auto file = start;
    auto r = record(0x06, body.size(), body);
    file.insert(file.end(), r.begin(), r.end());
    write_bytes(path, file);
    ReaderOptions options;
    auto reader = Reader::open(path, options);
    ASSERT_FALSE(reader.has_value()) << compression;
    EXPECT_NE(reader.error().message.find("offset 25"), std::string::npos) << reader.error().message;
  }
  // A schema whose data length is 4 GB inside a 30-byte record.
  {
    std::vector<std::byte> body(2 + 4 + 4 + 4);
    body[0] = std::byte{1};
    std::memset(body.data() + 10, 0xFF, 4);
    auto file = start;
    auto r = record(0x03, body.size(), body);
    file.insert(file.end(), r.begin(), r.end());
    write_bytes(path, file);
    auto reader = Reader::open(path);
    ASSERT_FALSE(reader.has_value());
    EXPECT_NE(reader.error().message.find("Schema"), std::string::npos) << reader.error().message;
  }

  // Random bytes after a valid start, and random flips of a valid file: never a crash, and when a
  // read succeeds, messages come in log-time order.
  test::write_recording(dir / "good.mcap", Compression::kZstd, 80, 4096);
  const auto good = read_bytes(dir / "good.mcap");
  std::mt19937 rng(11);
  for (int trial = 0; trial < 300; ++trial) {
    std::vector<std::byte> bytes;
    if (trial % 3 == 0) {
      const std::size_t noise = rng() % 2000;
      bytes.reserve(start.size() + noise);
      bytes = start;
      for (std::size_t i = 0; i < noise; ++i) bytes.push_back(std::byte(rng() & 0xFF));
    } else {
      bytes = good;
      for (int k = 0; k < 1 + trial % 4; ++k) bytes[rng() % bytes.size()] = std::byte(rng() & 0xFF);
      if (trial % 5 == 0) bytes.resize(rng() % bytes.size());
    }
    write_bytes(path, bytes);
    auto reader = Reader::open(path);
    if (reader) {
      std::uint64_t last = 0;
      bool ordered = true;
      (void)reader->read_messages([&](const MessageView& v) {
        ordered = ordered && v.log_time_ns >= last;
        last = v.log_time_ns;
        return true;
      });
      EXPECT_TRUE(ordered) << "trial " << trial;
      for (const auto& a : reader->attachment_indexes()) (void)reader->read_attachment(a);
      (void)reader->read_all_metadata();
    }
    (void)verify(path);
  }
  std::filesystem::remove_all(dir);
}

TEST(Mcap, WriterRefusesWhatItCannotWrite) {
  const auto dir = test::temp_dir("writer_errors");
  auto writer = Writer::open(dir / "w.mcap", {});
  ASSERT_TRUE(writer.has_value());
  const std::uint16_t s = writer->add_schema("s", "omgidl", as_bytes("x"));
  EXPECT_EQ(writer->add_schema("s", "omgidl", as_bytes("x")), s);  // the same schema, the same id
  EXPECT_NE(writer->add_schema("s", "omgidl", as_bytes("y")), s);
  const std::uint16_t c = writer->add_channel(s, "t", "cdr");
  const std::uint16_t orphan = writer->add_channel(77, "u", "cdr");
  const std::byte payload[3] = {};
  EXPECT_TRUE(writer->write(c, 0, 1, 1, payload));
  auto unknown = writer->write(55, 0, 1, 1, payload);
  ASSERT_FALSE(unknown.has_value());
  EXPECT_NE(unknown.error().message.find("channel 55"), std::string::npos);
  auto no_schema = writer->write(orphan, 0, 1, 1, payload);
  ASSERT_FALSE(no_schema.has_value());
  EXPECT_NE(no_schema.error().message.find("schema 77"), std::string::npos) << no_schema.error().message;
  EXPECT_EQ(writer->pending_messages(), 1u);
  ASSERT_TRUE(writer->close());
  EXPECT_TRUE(writer->close());  // idempotent
  EXPECT_FALSE(writer->write(c, 0, 1, 1, payload).has_value());
  EXPECT_FALSE(Writer::open(dir / "no" / "such" / "dir.mcap", {}).has_value());

  auto reader = Reader::open(dir / "w.mcap");
  ASSERT_TRUE(reader.has_value());
  EXPECT_EQ(reader->channels().size(), 1u);  // the orphan channel was never written
  EXPECT_EQ(reader->statistics().message_count, 1u);
  EXPECT_TRUE(verify(dir / "w.mcap").has_value());
  std::filesystem::remove_all(dir);
}

TEST(Mcap, AnEmptyRecordingIsValid) {
  const auto dir = test::temp_dir("empty");
  {
    auto writer = Writer::open(dir / "e.mcap", {});
    ASSERT_TRUE(writer.has_value());
  }  // closed by the destructor
  auto reader = Reader::open(dir / "e.mcap");
  ASSERT_TRUE(reader.has_value()) << reader.error().message;
  EXPECT_TRUE(reader->info().indexed);
  EXPECT_EQ(reader->statistics().message_count, 0u);
  auto n = reader->read_messages([](const MessageView&) { return true; });
  ASSERT_TRUE(n.has_value());
  EXPECT_EQ(*n, 0u);
  EXPECT_TRUE(verify(dir / "e.mcap").has_value());
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace vantage::mcap
