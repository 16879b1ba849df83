// verify(): one pass over the whole file, checking every record against the spec and every index
// and count in the summary against what the data section holds.
#include <algorithm>
#include <cstring>
#include <optional>
#include <set>

#include "file.hpp"
#include "vantage/mcap/reader.hpp"

namespace vantage::mcap {

using detail::Bytes;
using detail::File;
using detail::kRecordPrefix;

namespace {

std::unexpected<Error> bad(std::string message) { return fail(ErrorCode::kInvalidArgument, std::move(message)); }

bool same(const Schema& a, const Schema& b) {
  return a.id == b.id && a.name == b.name && a.encoding == b.encoding && a.data == b.data;
}
bool same(const Channel& a, const Channel& b) {
  return a.id == b.id && a.schema_id == b.schema_id && a.topic == b.topic && a.message_encoding == b.message_encoding &&
         a.metadata == b.metadata;
}

using Entries = std::vector<std::pair<std::uint64_t, std::uint64_t>>;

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
    if (auto r = walk(); !r) return std::unexpected(detail::in_file(file_.path(), r.error()));
    return report_;
  }

 private:
  Expected<void> walk();
  Expected<void> data_record(const detail::RecordPrefix& p);
  Expected<void> chunk(const detail::RecordPrefix& p);
  Expected<void> close_chunk();
  Expected<void> summary_record(const detail::RecordPrefix& p);
  Expected<void> footer(const detail::RecordPrefix& p);
  Expected<void> truncated(std::uint64_t pos, std::string reason);

  Expected<void> read_content(const detail::RecordPrefix& p) {
    if (auto r = file_.read(p.offset + kRecordPrefix, p.length, content_); !r) return r;
    return {};
  }
  void crc_record(std::uint32_t& crc, const detail::RecordPrefix& p, std::span<const std::byte> content) {
    std::byte prefix[kRecordPrefix];
    prefix[0] = std::byte{p.opcode};
    std::memcpy(prefix + 1, &p.length, 8);
    crc = detail::crc32(crc, prefix);
    crc = detail::crc32(crc, content);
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
  detail::LoadedChunk loaded_;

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
  std::vector<detail::SummaryOffset> groups_;  // as found
  std::set<std::uint8_t> closed_groups_;
  std::vector<detail::SummaryOffset> offsets_;  // as the SummaryOffset records say
  std::set<std::uint64_t> indexed_chunks_;
  std::set<std::uint64_t> indexed_attachments_;
  std::set<std::uint64_t> indexed_metadata_;
  std::set<std::uint16_t> summary_schemas_;
  std::set<std::uint16_t> summary_channels_;
  std::optional<Statistics> summary_stats_;
  bool footer_seen_ = false;
};

Expected<void> Verifier::truncated(std::uint64_t pos, std::string reason) {
  const std::string what = fmt::format("{}; the file is truncated (no Footer): {} messages in {} complete chunks "
                                       "before offset {}",
                                       reason, report_.messages, report_.chunks, pos);
  if (!options_.allow_truncated) return bad(what);
  report_.truncated = true;
  report_.valid_end = pos;
  report_.truncation_reason = what;
  return {};
}

Expected<void> Verifier::walk() {
  const std::uint64_t size = file_.size();
  Bytes b;
  if (size < 8) return bad(fmt::format("offset 0: {} bytes; an MCAP file starts with the 8-byte magic", size));
  if (auto r = file_.read(0, 8, b); !r) return r;
  if (std::memcmp(b.data(), kMagic, 8) != 0) return bad("offset 0: not an MCAP file (the first 8 bytes are not the MCAP magic)");
  data_crc_ = detail::crc32(0, b);
  std::uint64_t pos = 8;
  bool first = true;
  while (true) {
    if (pos == size) return truncated(pos, fmt::format("offset {}: the file ends after a complete record", pos));
    const std::uint64_t left = size - pos;
    if (left < kRecordPrefix) {
      return truncated(pos, fmt::format("offset {}: the file ends {} bytes into a record's 9-byte prefix", pos, left));
    }
    auto p = detail::read_prefix(file_, pos);
    if (!p) return std::unexpected(p.error());
    const std::string_view name = opcode_name(p->opcode);
    if (p->opcode == 0) return bad(fmt::format("offset {}: opcode 0x00 is not an MCAP record", pos));
    if (p->length > left - kRecordPrefix) {
      return truncated(pos, fmt::format("offset {}: {} record declares {} bytes, the file ends {} bytes into it", pos,
                                        name, p->length, left - kRecordPrefix));
    }
    ++report_.records_by_opcode[p->opcode];
    if (first) {
      if (p->opcode != static_cast<std::uint8_t>(Opcode::kHeader)) {
        return bad(fmt::format("offset {}: the first record is {} (opcode {:#04x}), not a Header", pos, name, p->opcode));
      }
      if (auto r = read_content(*p); !r) return r;
      if (auto h = detail::parse_header(content_, pos + kRecordPrefix); !h) return std::unexpected(h.error());
      crc_record(data_crc_, *p, content_);
      first = false;
    } else if (p->opcode == static_cast<std::uint8_t>(Opcode::kFooter)) {
      return footer(*p);
    } else if (section_ == Section::kData) {
      if (auto r = data_record(*p); !r) return r;
    } else {
      if (auto r = summary_record(*p); !r) return r;
    }
    pos = p->end();
  }
}

Expected<void> Verifier::close_chunk() {
  if (!open_chunk_) return {};
  const OpenChunk c = std::move(*open_chunk_);
  open_chunk_.reset();
  if (!c.indexed.empty()) {
    for (const auto& [channel, entries] : c.messages) {
      if (!c.indexed.contains(channel)) {
        return bad(fmt::format("chunk at offset {}: no MessageIndex record after it for channel {} ({} messages)",
                               c.offset, channel, entries.size()));
      }
    }
  }
  return {};
}

Expected<void> Verifier::data_record(const detail::RecordPrefix& p) {
  const std::uint64_t at = p.offset;
  const std::uint64_t content_at = at + kRecordPrefix;
  const auto op = static_cast<Opcode>(p.opcode);
  if (op == Opcode::kChunk) {
    if (auto r = close_chunk(); !r) return r;
    return chunk(p);
  }
  if (auto r = read_content(p); !r) return r;
  if (op == Opcode::kDataEnd) {
    if (auto r = close_chunk(); !r) return r;
    auto crc = detail::parse_data_end(content_, content_at);
    if (!crc) return std::unexpected(crc.error());
    if (*crc != 0 && *crc != data_crc_) {
      return bad(fmt::format("offset {}: data section CRC mismatch: DataEnd says {:#010x}, bytes 0..{} give {:#010x}", at,
                             *crc, at, data_crc_));
    }
    section_ = Section::kSummary;
    after_data_end_ = p.end();
    return {};
  }
  crc_record(data_crc_, p, content_);
  if (op == Opcode::kMessageIndex) {
    if (!open_chunk_) return bad(fmt::format("offset {}: a MessageIndex record that does not follow a chunk", at));
    auto mi = detail::parse_message_index(content_, content_at);
    if (!mi) return std::unexpected(mi.error());
    OpenChunk& c = *open_chunk_;
    auto it = c.messages.find(mi->channel_id);
    if (it == c.messages.end() && !mi->entries.empty()) {
      return bad(fmt::format("offset {}: MessageIndex for channel {}, which has no message in the chunk at {}", at,
                             mi->channel_id, c.offset));
    }
    if (!c.indexed.insert(mi->channel_id).second) {
      return bad(fmt::format("offset {}: a second MessageIndex for channel {} after the chunk at {}", at, mi->channel_id,
                             c.offset));
    }
    Entries got = mi->entries;
    Entries want = it == c.messages.end() ? Entries{} : it->second;
    std::sort(got.begin(), got.end());
    std::sort(want.begin(), want.end());
    if (got != want) {
      return bad(fmt::format("offset {}: MessageIndex for channel {} lists {} (time, offset) entries that do not match "
                             "the {} messages of the chunk at {}",
                             at, mi->channel_id, got.size(), want.size(), c.offset));
    }
    ChunkIndex& ci = chunks_.at(c.offset);
    ci.message_index_offsets[mi->channel_id] = at;
    ci.message_index_length += p.end() - at;
    return {};
  }
  if (auto r = close_chunk(); !r) return r;
  switch (op) {
    case Opcode::kSchema: {
      auto s = detail::parse_schema(content_, content_at);
      if (!s) return std::unexpected(s.error());
      return add_schema(*s, at);
    }
    case Opcode::kChannel: {
      auto c = detail::parse_channel(content_, content_at);
      if (!c) return std::unexpected(c.error());
      return add_channel(*c, at);
    }
    case Opcode::kMessage: {
      auto m = detail::parse_message(content_, content_at);
      if (!m) return std::unexpected(m.error());
      if (!channels_.contains(m->channel_id)) {
        return bad(fmt::format("offset {}: Message on channel {}, which no earlier Channel record defines", at,
                               m->channel_id));
      }
      count_message(m->channel_id, m->log_time_ns);
      if (options_.on_message) {
        options_.on_message(MessageView{m->channel_id, m->sequence, m->log_time_ns, m->publish_time_ns, m->data, 0});
      }
      return {};
    }
    case Opcode::kAttachment: {
      auto a = detail::parse_attachment(content_, content_at);
      if (!a) return std::unexpected(a.error());
      attachments_[at] = {at, p.end() - at, a->log_time_ns, a->create_time_ns, a->data.size(), a->name, a->media_type};
      ++stats_.attachment_count;
      return {};
    }
    case Opcode::kMetadata: {
      auto m = detail::parse_metadata(content_, content_at);
      if (!m) return std::unexpected(m.error());
      metadata_[at] = {at, p.end() - at, m->name};
      ++stats_.metadata_count;
      return {};
    }
    case Opcode::kHeader:
      return bad(fmt::format("offset {}: a second Header record", at));
    case Opcode::kChunkIndex:
    case Opcode::kAttachmentIndex:
    case Opcode::kStatistics:
    case Opcode::kMetadataIndex:
    case Opcode::kSummaryOffset:
      return bad(fmt::format("offset {}: a {} record in the data section (before DataEnd)", at, opcode_name(p.opcode)));
    default:
      return {};  // opcodes of newer spec versions or applications: skipped
  }
}

Expected<void> Verifier::chunk(const detail::RecordPrefix& p) {
  const std::uint64_t at = p.offset;
  if (auto r = detail::load_chunk(file_, at, p.end(), options_.max_chunk_uncompressed_bytes, scratch_, loaded_); !r) {
    return r;
  }
  crc_record(data_crc_, p, scratch_);
  const detail::ChunkHeader& h = loaded_.header;
  OpenChunk open;
  open.offset = at;
  std::uint64_t count = 0;
  std::uint64_t lo = UINT64_MAX;
  std::uint64_t hi = 0;
  auto r = detail::for_each_chunk_record(
      loaded_.records, at, [&](std::uint8_t op, std::span<const std::byte> c, std::uint64_t rec) -> Expected<void> {
        ++report_.records_by_opcode[op];
        switch (static_cast<Opcode>(op)) {
          case Opcode::kSchema: {
            auto s = detail::parse_schema(c, rec + kRecordPrefix);
            if (!s) return std::unexpected(s.error());
            return add_schema(*s, rec);
          }
          case Opcode::kChannel: {
            auto ch = detail::parse_channel(c, rec + kRecordPrefix);
            if (!ch) return std::unexpected(ch.error());
            return add_channel(*ch, rec);
          }
          case Opcode::kMessage: {
            auto m = detail::parse_message(c, rec + kRecordPrefix);
            if (!m) return std::unexpected(m.error());
            if (!channels_.contains(m->channel_id)) {
              return bad(fmt::format("Message on channel {}, which no earlier Channel record defines", m->channel_id));
            }
            if (m->log_time_ns < h.message_start_time_ns || m->log_time_ns > h.message_end_time_ns) {
              return bad(fmt::format("Message log time {} outside the chunk's range {}..{}", m->log_time_ns,
                                     h.message_start_time_ns, h.message_end_time_ns));
            }
            lo = std::min(lo, m->log_time_ns);
            hi = std::max(hi, m->log_time_ns);
            ++count;
            open.messages[m->channel_id].emplace_back(m->log_time_ns, rec);
            count_message(m->channel_id, m->log_time_ns);
            if (options_.on_message) {
              options_.on_message(MessageView{m->channel_id, m->sequence, m->log_time_ns, m->publish_time_ns, m->data, at});
            }
            return {};
          }
          default:
            if (op >= 0x80) return {};
            return bad(fmt::format("a {} record (opcode {:#04x}) inside a chunk", opcode_name(op), op));
        }
      });
  if (!r) return r;
  // The spec: start and end are the earliest and latest log times (0 for a chunk with none).
  if (count > 0 ? (lo != h.message_start_time_ns || hi != h.message_end_time_ns)
                : (h.message_start_time_ns != 0 || h.message_end_time_ns != 0)) {
    return bad(fmt::format("offset {}: Chunk says its messages span {}..{}, they span {}..{}", at,
                           h.message_start_time_ns, h.message_end_time_ns, count ? lo : 0, count ? hi : 0));
  }
  ChunkIndex ci;
  ci.message_start_time_ns = h.message_start_time_ns;
  ci.message_end_time_ns = h.message_end_time_ns;
  ci.chunk_start_offset = at;
  ci.chunk_length = p.end() - at;
  ci.compression = h.compression;
  ci.compressed_size = h.records_size;
  ci.uncompressed_size = h.uncompressed_size;
  chunks_[at] = std::move(ci);
  ++report_.chunks;
  ++stats_.chunk_count;
  open_chunk_ = std::move(open);
  return {};
}

Expected<void> Verifier::summary_record(const detail::RecordPrefix& p) {
  const std::uint64_t at = p.offset;
  const std::uint64_t content_at = at + kRecordPrefix;
  if (auto r = read_content(p); !r) return r;
  crc_record(summary_crc_, p, content_);
  const auto op = static_cast<Opcode>(p.opcode);
  report_.has_summary = true;
  if (op == Opcode::kSummaryOffset) {
    if (!summary_offset_start_) summary_offset_start_ = at;
    section_ = Section::kSummaryOffsets;
    auto so = detail::parse_summary_offset(content_, content_at);
    if (!so) return std::unexpected(so.error());
    offsets_.push_back(*so);
    return {};
  }
  if (section_ == Section::kSummaryOffsets) {
    return bad(fmt::format("offset {}: a {} record after the SummaryOffset records", at, opcode_name(p.opcode)));
  }
  if (!summary_start_) summary_start_ = at;
  // Summary records are grouped by opcode: a group that ended may not start again.
  if (groups_.empty() || groups_.back().group_opcode != p.opcode) {
    if (closed_groups_.contains(p.opcode)) {
      return bad(fmt::format("offset {}: a {} record apart from its group (the summary must be grouped by opcode)", at,
                             opcode_name(p.opcode)));
    }
    if (!groups_.empty()) closed_groups_.insert(groups_.back().group_opcode);
    groups_.push_back({p.opcode, at, 0});
  }
  groups_.back().group_length += p.end() - at;
  switch (op) {
    case Opcode::kSchema: {
      auto s = detail::parse_schema(content_, content_at);
      if (!s) return std::unexpected(s.error());
      auto it = schemas_.find(s->id);
      if (it == schemas_.end() || !same(it->second, *s)) {
        return bad(fmt::format("offset {}: summary Schema {} is not a copy of a data section Schema", at, s->id));
      }
      summary_schemas_.insert(s->id);
      return {};
    }
    case Opcode::kChannel: {
      auto c = detail::parse_channel(content_, content_at);
      if (!c) return std::unexpected(c.error());
      auto it = channels_.find(c->id);
      if (it == channels_.end() || !same(it->second, *c)) {
        return bad(fmt::format("offset {}: summary Channel {} is not a copy of a data section Channel", at, c->id));
      }
      summary_channels_.insert(c->id);
      return {};
    }
    case Opcode::kChunkIndex: {
      auto c = detail::parse_chunk_index(content_, content_at);
      if (!c) return std::unexpected(c.error());
      auto it = chunks_.find(c->chunk_start_offset);
      if (it == chunks_.end()) {
        return bad(fmt::format("offset {}: ChunkIndex points at offset {}, where no Chunk record starts", at,
                               c->chunk_start_offset));
      }
      const ChunkIndex& w = it->second;
      std::string diff;
      if (c->chunk_length != w.chunk_length) diff = fmt::format("chunk_length {} (is {})", c->chunk_length, w.chunk_length);
      else if (c->message_start_time_ns != w.message_start_time_ns || c->message_end_time_ns != w.message_end_time_ns)
        diff = fmt::format("time range {}..{} (is {}..{})", c->message_start_time_ns, c->message_end_time_ns,
                           w.message_start_time_ns, w.message_end_time_ns);
      else if (c->compression != w.compression) diff = fmt::format("compression '{}' (is '{}')", c->compression, w.compression);
      else if (c->compressed_size != w.compressed_size || c->uncompressed_size != w.uncompressed_size)
        diff = fmt::format("sizes {}/{} (are {}/{})", c->compressed_size, c->uncompressed_size, w.compressed_size,
                           w.uncompressed_size);
      else if (!c->message_index_offsets.empty() &&
               (c->message_index_offsets != w.message_index_offsets || c->message_index_length != w.message_index_length))
        diff = fmt::format("message index offsets/length ({} channels, {} bytes; the file has {} channels, {} bytes)",
                           c->message_index_offsets.size(), c->message_index_length, w.message_index_offsets.size(),
                           w.message_index_length);
      if (!diff.empty()) {
        return bad(fmt::format("offset {}: ChunkIndex for the chunk at {} has the wrong {}", at, c->chunk_start_offset, diff));
      }
      if (!indexed_chunks_.insert(c->chunk_start_offset).second) {
        return bad(fmt::format("offset {}: a second ChunkIndex for the chunk at {}", at, c->chunk_start_offset));
      }
      return {};
    }
    case Opcode::kAttachmentIndex: {
      auto a = detail::parse_attachment_index(content_, content_at);
      if (!a) return std::unexpected(a.error());
      auto it = attachments_.find(a->offset);
      if (it == attachments_.end() || it->second.length != a->length || it->second.log_time_ns != a->log_time_ns ||
          it->second.create_time_ns != a->create_time_ns || it->second.data_size != a->data_size ||
          it->second.name != a->name || it->second.media_type != a->media_type) {
        return bad(fmt::format("offset {}: AttachmentIndex '{}' (offset {}) does not match an Attachment record", at,
                               a->name, a->offset));
      }
      indexed_attachments_.insert(a->offset);
      return {};
    }
    case Opcode::kMetadataIndex: {
      auto m = detail::parse_metadata_index(content_, content_at);
      if (!m) return std::unexpected(m.error());
      auto it = metadata_.find(m->offset);
      if (it == metadata_.end() || it->second.length != m->length || it->second.name != m->name) {
        return bad(fmt::format("offset {}: MetadataIndex '{}' (offset {}) does not match a Metadata record", at, m->name,
                               m->offset));
      }
      indexed_metadata_.insert(m->offset);
      return {};
    }
    case Opcode::kStatistics: {
      if (summary_stats_) return bad(fmt::format("offset {}: a second Statistics record", at));
      auto s = detail::parse_statistics(content_, content_at);
      if (!s) return std::unexpected(s.error());
      summary_stats_ = *s;
      return {};
    }
    case Opcode::kHeader:
    case Opcode::kMessage:
    case Opcode::kChunk:
    case Opcode::kMessageIndex:
    case Opcode::kAttachment:
    case Opcode::kMetadata:
    case Opcode::kDataEnd:
      return bad(fmt::format("offset {}: a {} record in the summary section", at, opcode_name(p.opcode)));
    default:
      return {};
  }
}

Expected<void> Verifier::footer(const detail::RecordPrefix& p) {
  const std::uint64_t at = p.offset;
  if (section_ == Section::kData) return bad(fmt::format("offset {}: Footer without a DataEnd record before it", at));
  if (auto r = read_content(p); !r) return r;
  auto f = detail::parse_footer(content_, at + kRecordPrefix);
  if (!f) return std::unexpected(f.error());
  const std::uint64_t size = file_.size();
  const std::uint64_t end = p.end();
  if (size - end < 8) {
    return truncated(end, fmt::format("offset {}: the file ends {} bytes into the trailing magic", end, size - end));
  }
  Bytes magic;
  if (auto r = file_.read(end, 8, magic); !r) return r;
  if (std::memcmp(magic.data(), kMagic, 8) != 0) {
    return bad(fmt::format("offset {}: the bytes after the Footer are not the MCAP magic", end));
  }
  if (end + 8 != size) return bad(fmt::format("offset {}: {} bytes after the trailing magic", end + 8, size - end - 8));

  const std::uint64_t want_start = summary_start_.value_or(0);
  const std::uint64_t want_offsets = summary_offset_start_.value_or(0);
  if (f->summary_start != want_start) {
    return bad(fmt::format("offset {}: Footer summary_start is {}, the summary starts at {}", at, f->summary_start,
                           want_start));
  }
  if (f->summary_offset_start != want_offsets) {
    return bad(fmt::format("offset {}: Footer summary_offset_start is {}, the SummaryOffset records start at {}", at,
                           f->summary_offset_start, want_offsets));
  }
  if (f->summary_crc != 0) {
    std::uint32_t crc = summary_crc_;
    crc = detail::crc32(crc, std::span<const std::byte>(reinterpret_cast<const std::byte*>(&p.opcode), 1));
    crc = detail::crc32(crc, std::span<const std::byte>(reinterpret_cast<const std::byte*>(&p.length), 8));
    crc = detail::crc32(crc, std::span<const std::byte>(content_).first(16));
    if (crc != f->summary_crc) {
      return bad(fmt::format("offset {}: summary CRC mismatch: the Footer says {:#010x}, bytes {}..{} give {:#010x}",
                             after_data_end_, f->summary_crc, after_data_end_, at + kRecordPrefix + 16, crc));
    }
  }
  // Every group the SummaryOffset records name, exactly where it is.
  for (const auto& o : offsets_) {
    auto g = std::find_if(groups_.begin(), groups_.end(), [&](const auto& x) { return x.group_opcode == o.group_opcode; });
    if (g == groups_.end() || g->group_start != o.group_start || g->group_length != o.group_length) {
      return bad(fmt::format("SummaryOffset for {} says {} bytes at {}, the group is {}", opcode_name(o.group_opcode),
                             o.group_length, o.group_start,
                             g == groups_.end() ? std::string("absent")
                                                : fmt::format("{} bytes at {}", g->group_length, g->group_start)));
    }
  }
  if (!indexed_chunks_.empty() && indexed_chunks_.size() != chunks_.size()) {
    return bad(fmt::format("the summary indexes {} of the {} chunks", indexed_chunks_.size(), chunks_.size()));
  }
  if (!indexed_attachments_.empty() && indexed_attachments_.size() != attachments_.size()) {
    return bad(fmt::format("the summary indexes {} of the {} attachments", indexed_attachments_.size(), attachments_.size()));
  }
  if (!indexed_metadata_.empty() && indexed_metadata_.size() != metadata_.size()) {
    return bad(fmt::format("the summary indexes {} of the {} metadata records", indexed_metadata_.size(), metadata_.size()));
  }
  if (!indexed_chunks_.empty()) {
    // The spec: a chunk index needs its channels (and their schemas) in the summary.
    for (const auto& [id, ch] : channels_) {
      if (report_.messages_by_channel.contains(id) && !summary_channels_.contains(id)) {
        return bad(fmt::format("the summary has chunk indexes but no copy of Channel {} ('{}')", id, ch.topic));
      }
      if (report_.messages_by_channel.contains(id) && ch.schema_id != 0 && !summary_schemas_.contains(ch.schema_id)) {
        return bad(fmt::format("the summary has chunk indexes but no copy of Schema {}", ch.schema_id));
      }
    }
  }
  if (summary_stats_) {
    Statistics want = stats_;
    want.schema_count = static_cast<std::uint16_t>(schemas_.size());
    want.channel_count = static_cast<std::uint32_t>(channels_.size());
    const Statistics& s = *summary_stats_;
    auto counts = s.channel_message_counts;
    std::erase_if(counts, [](const auto& kv) { return kv.second == 0; });
    std::string diff;
    if (s.message_count != want.message_count) diff = fmt::format("message_count {} (the file has {})", s.message_count, want.message_count);
    else if (s.schema_count != want.schema_count) diff = fmt::format("schema_count {} (the file has {})", s.schema_count, want.schema_count);
    else if (s.channel_count != want.channel_count) diff = fmt::format("channel_count {} (the file has {})", s.channel_count, want.channel_count);
    else if (s.attachment_count != want.attachment_count) diff = fmt::format("attachment_count {} (the file has {})", s.attachment_count, want.attachment_count);
    else if (s.metadata_count != want.metadata_count) diff = fmt::format("metadata_count {} (the file has {})", s.metadata_count, want.metadata_count);
    else if (s.chunk_count != want.chunk_count) diff = fmt::format("chunk_count {} (the file has {})", s.chunk_count, want.chunk_count);
    else if (s.message_start_time_ns != want.message_start_time_ns || s.message_end_time_ns != want.message_end_time_ns)
      diff = fmt::format("time range {}..{} (the file's is {}..{})", s.message_start_time_ns, s.message_end_time_ns,
                         want.message_start_time_ns, want.message_end_time_ns);
    else if (!s.channel_message_counts.empty() && counts != want.channel_message_counts) diff = "channel_message_counts";
    if (!diff.empty()) return bad(fmt::format("the summary's Statistics record has the wrong {}", diff));
  }
  report_.valid_end = size;
  footer_seen_ = true;
  return {};
}

}  // namespace

Expected<VerifyReport> verify(const std::filesystem::path& path, const VerifyOptions& options) {
  auto file = File::open(path);
  if (!file) return std::unexpected(file.error());
  return Verifier(std::move(*file), options).run();
}

}  // namespace vantage::mcap
