// The data section read record by record: a file without a usable summary (kill -9, power cut, an
// unchunked writer) gives its schemas, channels, chunks, messages, attachments and metadata, and
// where it ends early, what was lost.
#include <algorithm>

#include "reader_impl.hpp"

namespace vantage::mcap {

using detail::bad;
using detail::Bytes;
using detail::kRecordPrefix;
using detail::RecordPrefix;
using detail::ScanPass;

Expected<void> Reader::Impl::scan() {
  chunk_indexes.clear();
  attachment_indexes.clear();
  metadata_indexes.clear();
  loose.clear();
  statistics = Statistics{};
  has_statistics_record = false;
  ScanPass pass;
  pass.size = file.size();
  pass.pos = data_start;
  while (true) {
    auto record = next_record(pass);
    if (!record) return std::unexpected(record.error());
    if (!*record) break;
    if (auto r = scan_record(**record, pass); !r) return r;
    if ((*record)->opcode == static_cast<std::uint8_t>(Opcode::kFooter)) break;
    pass.pos = (*record)->end();
  }
  if (pass.in_data) data_limit = info.truncated ? info.valid_end : pass.pos;
  statistics.schema_count = static_cast<std::uint16_t>(schemas.size());
  statistics.channel_count = static_cast<std::uint32_t>(channels.size());
  return {};
}

void Reader::Impl::truncated(const ScanPass& pass, std::string reason) {
  info.truncated = true;
  info.valid_end = pass.pos;
  info.lost_bytes = pass.size - pass.pos;
  info.reason = std::move(reason);
}

Expected<bool> Reader::Impl::all_zero_from(std::uint64_t from) const {
  Bytes b;
  for (std::uint64_t p = from; p < file.size();) {
    const std::uint64_t n = std::min<std::uint64_t>(file.size() - p, 1 << 20);
    if (auto r = file.read(p, n, b); !r) return std::unexpected(r.error());
    if (std::any_of(b.begin(), b.end(), [](std::byte x) { return x != std::byte{0}; })) return false;
    p += n;
  }
  return true;
}

Expected<std::optional<RecordPrefix>> Reader::Impl::next_record(ScanPass& pass) {
  const std::uint64_t pos = pass.pos;
  if (pos == pass.size) {
    truncated(pass, fmt::format("offset {}: the file ends after a complete record, without {}", pos,
                                pass.in_data ? "DataEnd, summary and Footer" : "a Footer"));
    return std::nullopt;
  }
  const std::uint64_t left = pass.size - pos;
  Bytes head;
  if (auto r = file.read(pos, std::min<std::uint64_t>(left, kRecordPrefix), head); !r) return std::unexpected(r.error());
  if (head[0] == std::byte{0}) {
    // A zero-filled tail is what a power cut leaves: the size grew, the data never reached the disk.
    auto zero = all_zero_from(pos);
    if (!zero) return std::unexpected(zero.error());
    if (!*zero) return bad(fmt::format("offset {}: opcode 0x00 is not an MCAP record", pos));
    truncated(pass,
              fmt::format("offset {}: the last {} bytes are zeros (space whose data never reached the disk)", pos, left));
    return std::nullopt;
  }
  if (left < kRecordPrefix) {
    info.lost_record_opcode = static_cast<std::uint8_t>(head[0]);
    truncated(pass, fmt::format("offset {}: the file ends {} bytes into a record's 9-byte prefix", pos, left));
    return std::nullopt;
  }
  RecordPrefix record;
  record.offset = pos;
  record.opcode = static_cast<std::uint8_t>(head[0]);
  std::memcpy(&record.length, head.data() + 1, 8);
  const std::string_view name = opcode_name(record.opcode);
  if (record.length > left - kRecordPrefix) {
    info.lost_record_opcode = record.opcode;
    if (record.opcode == static_cast<std::uint8_t>(Opcode::kChunk) && left >= kRecordPrefix + 16) {
      // The lost chunk's time range says which messages a recovered file is missing.
      Bytes times;
      if (auto r = file.read(pos + kRecordPrefix, 16, times); !r) return std::unexpected(r.error());
      std::uint64_t t[2];
      std::memcpy(t, times.data(), 16);
      info.lost_chunk_start_ns = t[0];
      info.lost_chunk_end_ns = t[1];
    }
    truncated(pass, fmt::format("offset {}: {} record declares {} bytes, the file ends {} bytes into it", pos, name,
                                record.length, left - kRecordPrefix));
    return std::nullopt;
  }
  if (record.length > options.max_record_bytes) {
    return bad(fmt::format("offset {}: {} record of {} bytes exceeds this reader's limit of {}", pos, name,
                           record.length, options.max_record_bytes));
  }
  return record;
}

Expected<void> Reader::Impl::scan_record(const RecordPrefix& record, ScanPass& pass) {
  const bool was_after_chunk = pass.after_chunk;
  pass.after_chunk = false;
  switch (static_cast<Opcode>(record.opcode)) {
    case Opcode::kHeader:
      return bad(fmt::format("offset {}: a second Header record", record.offset));
    case Opcode::kSchema:
    case Opcode::kChannel:
      return scan_definition(record, pass);
    case Opcode::kMessage:
      return scan_message(record, pass);
    case Opcode::kChunk:
      return scan_chunk(record, pass);
    case Opcode::kMessageIndex:
      return scan_message_index(record, pass, was_after_chunk);
    case Opcode::kAttachment:
      return scan_attachment(record, pass);
    case Opcode::kMetadata:
      return scan_metadata(record, pass);
    case Opcode::kDataEnd:
      if (!pass.in_data) return bad(fmt::format("offset {}: a second DataEnd record", record.offset));
      pass.in_data = false;
      data_limit = record.offset;
      return {};
    case Opcode::kFooter:
      return scan_footer(record, pass);
    default:
      return {};  // summary records, and opcodes of newer spec versions or applications: skipped
  }
}

Expected<void> Reader::Impl::scan_definition(const RecordPrefix& record, ScanPass& pass) {
  if (!pass.in_data) return {};  // summary copies; the data section's records count
  const std::uint64_t content_at = record.offset + kRecordPrefix;
  if (auto r = file.read(content_at, record.length, pass.content); !r) return r;
  if (record.opcode == static_cast<std::uint8_t>(Opcode::kSchema)) {
    auto s = detail::parse_schema(pass.content, content_at);
    if (!s) return std::unexpected(s.error());
    return add_schema(std::move(*s), record.offset);
  }
  auto c = detail::parse_channel(pass.content, content_at);
  if (!c) return std::unexpected(c.error());
  return add_channel(std::move(*c), record.offset);
}

Expected<void> Reader::Impl::scan_message(const RecordPrefix& record, ScanPass& pass) {
  const std::uint64_t pos = record.offset;
  if (!pass.in_data) return bad(fmt::format("offset {}: a Message record after DataEnd", pos));
  if (auto r = file.read(pos + kRecordPrefix, record.length, pass.content); !r) return r;
  auto m = detail::parse_message(pass.content, pos + kRecordPrefix);
  if (!m) return std::unexpected(m.error());
  if (!channels.contains(m->channel_id)) {
    return bad(
        fmt::format("offset {}: Message on channel {}, which no earlier Channel record defines", pos, m->channel_id));
  }
  loose.push_back({m->log_time_ns, m->log_time_ns, pos, record.end() - pos, false, nullptr});
  Statistics& s = statistics;
  s.message_start_time_ns = s.message_count == 0 ? m->log_time_ns : std::min(s.message_start_time_ns, m->log_time_ns);
  s.message_end_time_ns = s.message_count == 0 ? m->log_time_ns : std::max(s.message_end_time_ns, m->log_time_ns);
  ++s.message_count;
  ++s.channel_message_counts[m->channel_id];
  return {};
}

Expected<void> Reader::Impl::scan_chunk(const RecordPrefix& record, ScanPass& pass) {
  const std::uint64_t pos = record.offset;
  if (!pass.in_data) return bad(fmt::format("offset {}: a Chunk record after DataEnd", pos));
  if (auto r = detail::load_chunk(file, pos, record.end(), options.max_chunk_uncompressed_bytes, pass.scratch,
                                  pass.chunk);
      !r) {
    return r;
  }
  ChunkIndex index = detail::chunk_index_of(pass.chunk.header, pos, record.end() - pos);
  std::uint64_t count = 0;
  auto r = detail::for_each_chunk_record(
      pass.chunk.records, pos, [&](std::uint8_t op, std::span<const std::byte> c, std::uint64_t at) {
        return chunk_record(op, c, at, index, count);
      });
  if (!r) return r;
  if (count > 0) {
    Statistics& s = statistics;
    const bool first = s.message_count == 0;
    s.message_start_time_ns =
        first ? index.message_start_time_ns : std::min(s.message_start_time_ns, index.message_start_time_ns);
    s.message_end_time_ns = first ? index.message_end_time_ns : std::max(s.message_end_time_ns, index.message_end_time_ns);
    s.message_count += count;
  }
  ++statistics.chunk_count;
  chunk_indexes.push_back(std::move(index));
  pass.after_chunk = true;
  return {};
}

Expected<void> Reader::Impl::chunk_record(std::uint8_t op, std::span<const std::byte> content, std::uint64_t at,
                                          const ChunkIndex& index, std::uint64_t& count) {
  switch (static_cast<Opcode>(op)) {
    case Opcode::kSchema: {
      auto s = detail::parse_schema(content, at + kRecordPrefix);
      if (!s) return std::unexpected(s.error());
      return add_schema(std::move(*s), at);
    }
    case Opcode::kChannel: {
      auto ch = detail::parse_channel(content, at + kRecordPrefix);
      if (!ch) return std::unexpected(ch.error());
      return add_channel(std::move(*ch), at);
    }
    case Opcode::kMessage: {
      auto m = detail::parse_message(content, at + kRecordPrefix);
      if (!m) return std::unexpected(m.error());
      if (!channels.contains(m->channel_id)) {
        return bad(fmt::format("Message on channel {}, which no earlier Channel record defines", m->channel_id));
      }
      if (m->log_time_ns < index.message_start_time_ns || m->log_time_ns > index.message_end_time_ns) {
        return bad(fmt::format("Message log time {} outside the chunk's range {}..{}", m->log_time_ns,
                               index.message_start_time_ns, index.message_end_time_ns));
      }
      ++count;
      ++statistics.channel_message_counts[m->channel_id];
      return {};
    }
    default:
      if (op >= 0x80) return {};
      return bad(fmt::format("a {} record (opcode {:#04x}) inside a chunk", opcode_name(op), op));
  }
}

Expected<void> Reader::Impl::scan_message_index(const RecordPrefix& record, ScanPass& pass, bool was_after_chunk) {
  if (!pass.in_data || !was_after_chunk || chunk_indexes.empty()) return {};
  const std::uint64_t content_at = record.offset + kRecordPrefix;
  if (auto r = file.read(content_at, record.length, pass.content); !r) return r;
  auto mi = detail::parse_message_index(pass.content, content_at);
  if (!mi) return std::unexpected(mi.error());
  chunk_indexes.back().message_index_offsets[mi->channel_id] = record.offset;
  chunk_indexes.back().message_index_length += record.end() - record.offset;
  pass.after_chunk = true;
  return {};
}

Expected<void> Reader::Impl::scan_attachment(const RecordPrefix& record, ScanPass& pass) {
  const std::uint64_t pos = record.offset;
  if (!pass.in_data) return bad(fmt::format("offset {}: an Attachment record after DataEnd", pos));
  if (auto r = file.read(pos + kRecordPrefix, record.length, pass.content); !r) return r;
  auto a = detail::parse_attachment(pass.content, pos + kRecordPrefix);
  if (!a) return std::unexpected(a.error());
  attachment_indexes.push_back(
      {pos, record.end() - pos, a->log_time_ns, a->create_time_ns, a->data.size(), a->name, a->media_type});
  ++statistics.attachment_count;
  return {};
}

Expected<void> Reader::Impl::scan_metadata(const RecordPrefix& record, ScanPass& pass) {
  const std::uint64_t pos = record.offset;
  if (!pass.in_data) return bad(fmt::format("offset {}: a Metadata record after DataEnd", pos));
  if (auto r = file.read(pos + kRecordPrefix, record.length, pass.content); !r) return r;
  auto m = detail::parse_metadata(pass.content, pos + kRecordPrefix);
  if (!m) return std::unexpected(m.error());
  metadata_indexes.push_back({pos, record.end() - pos, m->name});
  ++statistics.metadata_count;
  return {};
}

Expected<void> Reader::Impl::scan_footer(const RecordPrefix& record, ScanPass& pass) {
  const std::uint64_t content_at = record.offset + kRecordPrefix;
  if (auto r = file.read(content_at, record.length, pass.content); !r) return r;
  if (auto f = detail::parse_footer(pass.content, content_at); !f) return std::unexpected(f.error());
  const std::uint64_t end = record.end();
  const std::uint64_t size = pass.size;
  if (size - end < 8) {
    pass.pos = end;
    truncated(pass, fmt::format("offset {}: the file ends {} bytes into the trailing magic", end, size - end));
    info.valid_end = end;
    return {};
  }
  Bytes magic;
  if (auto r = file.read(end, 8, magic); !r) return r;
  if (!detail::is_magic(magic)) {
    return bad(fmt::format("offset {}: the bytes after the Footer are not the MCAP magic", end));
  }
  if (end + 8 != size) return bad(fmt::format("offset {}: {} bytes after the trailing magic", end + 8, size - end - 8));
  info.valid_end = size;
  return {};
}

}  // namespace vantage::mcap
