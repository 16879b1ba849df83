#pragma once
// The state of verify()'s one pass over a file: what the data section held, what the summary
// says about it, and the checks between them. verify.cpp walks the data section, verify_summary.cpp
// checks the summary and the footer against it.

#include <algorithm>
#include <cstring>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "file.hpp"
#include "vantage/mcap/reader.hpp"

namespace vantage::mcap::detail {

inline bool same(const Schema& a, const Schema& b) {
  return a.id == b.id && a.name == b.name && a.encoding == b.encoding && a.data == b.data;
}
inline bool same(const Channel& a, const Channel& b) {
  return a.id == b.id && a.schema_id == b.schema_id && a.topic == b.topic && a.message_encoding == b.message_encoding &&
         a.metadata == b.metadata;
}

using Entries = std::vector<std::pair<std::uint64_t, std::uint64_t>>;

/// The earliest and latest log time of a chunk's messages, and how many it holds.
struct ChunkSpan {
  std::uint64_t count = 0;
  std::uint64_t lo = UINT64_MAX;
  std::uint64_t hi = 0;
};

/// A chunk just read, until the MessageIndex records after it are checked.
struct OpenChunk {
  std::uint64_t offset = 0;
  std::map<std::uint16_t, Entries> messages;  // (log time, offset in records) per channel
  std::set<std::uint16_t> indexed;
};

class Verifier {
 public:
  Verifier(File file, const VerifyOptions& options) : file_(std::move(file)), options_(options) {
    report_.file_size = file_.size();
  }

  Expected<VerifyReport> run() {
    if (auto r = walk(); !r) return std::unexpected(in_file(file_.path(), r.error()));
    return report_;
  }

 private:
  // The data section (verify.cpp).
  Expected<void> walk();
  Expected<void> data_record(const RecordPrefix& p);
  Expected<void> data_end(const RecordPrefix& p);
  Expected<void> message_index(const RecordPrefix& p);
  Expected<void> chunk(const RecordPrefix& p);
  Expected<void> chunk_record(std::uint8_t op, std::span<const std::byte> c, std::uint64_t rec, OpenChunk& open,
                              ChunkSpan& span);
  Expected<void> close_chunk();
  Expected<void> truncated(std::uint64_t pos, std::string reason);
  // The summary and the footer (verify_summary.cpp).
  Expected<void> summary_record(const RecordPrefix& p);
  Expected<void> summary_group(const RecordPrefix& p);
  Expected<void> summary_definition(Opcode op, std::uint64_t at);
  Expected<void> summary_chunk_index(std::uint64_t at);
  Expected<void> summary_record_index(Opcode op, std::uint64_t at);
  Expected<void> footer(const RecordPrefix& p);
  Expected<void> check_summary_place(const Footer& f, const RecordPrefix& p);
  Expected<void> check_summary_coverage() const;
  Expected<void> check_statistics() const;

  Expected<void> read_content(const RecordPrefix& p) {
    if (auto r = file_.read(p.offset + kRecordPrefix, p.length, content_); !r) return r;
    return {};
  }
  void crc_record(std::uint32_t& crc, const RecordPrefix& p, std::span<const std::byte> content) {
    std::byte prefix[kRecordPrefix];
    prefix[0] = std::byte{p.opcode};
    std::memcpy(prefix + 1, &p.length, 8);
    crc = crc32(crc, prefix);
    crc = crc32(crc, content);
  }
  void count_message(std::uint16_t channel, std::uint64_t log_time_ns) {
    Statistics& s = stats_;
    s.message_start_time_ns = s.message_count == 0 ? log_time_ns : std::min(s.message_start_time_ns, log_time_ns);
    s.message_end_time_ns = s.message_count == 0 ? log_time_ns : std::max(s.message_end_time_ns, log_time_ns);
    ++s.message_count;
    ++s.channel_message_counts[channel];
    ++report_.messages_by_channel[channel];
    ++report_.messages;
  }
  Expected<void> add_schema(const Schema& s, std::uint64_t at) {
    auto [it, added] = schemas_.try_emplace(s.id, s);
    if (!added && !same(it->second, s)) {
      return bad(fmt::format("offset {}: Schema {} differs from an earlier Schema record with the same id", at, s.id));
    }
    return {};
  }
  Expected<void> add_channel(const Channel& c, std::uint64_t at) {
    if (c.schema_id != 0 && !schemas_.contains(c.schema_id)) {
      return bad(fmt::format("offset {}: Channel {} ('{}') names schema {}, which no earlier Schema record defines", at,
                             c.id, c.topic, c.schema_id));
    }
    auto [it, added] = channels_.try_emplace(c.id, c);
    if (!added && !same(it->second, c)) {
      return bad(fmt::format("offset {}: Channel {} differs from an earlier Channel record with the same id", at, c.id));
    }
    return {};
  }

  File file_;
  const VerifyOptions& options_;
  VerifyReport report_;
  Bytes content_;
  Bytes scratch_;
  LoadedChunk loaded_;

  enum class Section { kData, kSummary, kSummaryOffsets } section_ = Section::kData;
  std::uint32_t data_crc_ = 0;
  std::uint32_t summary_crc_ = 0;  // over everything after DataEnd
  std::uint64_t after_data_end_ = 0;
  std::map<std::uint16_t, Schema> schemas_;
  std::map<std::uint16_t, Channel> channels_;
  std::optional<OpenChunk> open_chunk_;
  std::map<std::uint64_t, ChunkIndex> chunks_;  // by offset, as the index should describe them
  std::map<std::uint64_t, AttachmentIndex> attachments_;
  std::map<std::uint64_t, MetadataIndex> metadata_;
  Statistics stats_;

  // Summary state.
  std::optional<std::uint64_t> summary_start_;
  std::optional<std::uint64_t> summary_offset_start_;
  std::vector<SummaryOffset> groups_;  // as found
  std::set<std::uint8_t> closed_groups_;
  std::vector<SummaryOffset> offsets_;  // as the SummaryOffset records say
  std::set<std::uint64_t> indexed_chunks_;
  std::set<std::uint64_t> indexed_attachments_;
  std::set<std::uint64_t> indexed_metadata_;
  std::set<std::uint16_t> summary_schemas_;
  std::set<std::uint16_t> summary_channels_;
  std::optional<Statistics> summary_stats_;
  bool footer_seen_ = false;
};

}  // namespace vantage::mcap::detail
