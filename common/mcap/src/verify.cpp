// verify(): one pass over the whole file, checking every record against the spec and every index
// and count in the summary against what the data section holds. This part walks the file and
// checks the data section; verify_summary.cpp checks the summary and the footer.
#include "verifier.hpp"

namespace vantage::mcap {
namespace detail {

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
  data_crc_ = crc32(0, b);
  std::uint64_t pos = 8;
  bool first = true;
  while (true) {
    if (pos == size) return truncated(pos, fmt::format("offset {}: the file ends after a complete record", pos));
    const std::uint64_t left = size - pos;
    if (left < kRecordPrefix) {
      return truncated(pos, fmt::format("offset {}: the file ends {} bytes into a record's 9-byte prefix", pos, left));
    }
    auto p = read_prefix(file_, pos);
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
      if (auto h = parse_header(content_, pos + kRecordPrefix); !h) return std::unexpected(h.error());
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

Expected<void> Verifier::data_record(const RecordPrefix& p) {
  const std::uint64_t at = p.offset;
  const std::uint64_t content_at = at + kRecordPrefix;
  const auto op = static_cast<Opcode>(p.opcode);
  if (op == Opcode::kChunk) {
    if (auto r = close_chunk(); !r) return r;
    return chunk(p);
  }
  if (auto r = read_content(p); !r) return r;
  if (op == Opcode::kDataEnd) return data_end(p);
  crc_record(data_crc_, p, content_);
  if (op == Opcode::kMessageIndex) return message_index(p);
  if (auto r = close_chunk(); !r) return r;
  switch (op) {
    case Opcode::kSchema: {
      auto s = parse_schema(content_, content_at);
      if (!s) return std::unexpected(s.error());
      return add_schema(*s, at);
    }
    case Opcode::kChannel: {
      auto c = parse_channel(content_, content_at);
      if (!c) return std::unexpected(c.error());
      return add_channel(*c, at);
    }
    case Opcode::kMessage: {
      auto m = parse_message(content_, content_at);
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
      auto a = parse_attachment(content_, content_at);
      if (!a) return std::unexpected(a.error());
      attachments_[at] = {at, p.end() - at, a->log_time_ns, a->create_time_ns, a->data.size(), a->name, a->media_type};
      ++stats_.attachment_count;
      return {};
    }
    case Opcode::kMetadata: {
      auto m = parse_metadata(content_, content_at);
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

Expected<void> Verifier::data_end(const RecordPrefix& p) {
  const std::uint64_t at = p.offset;
  if (auto r = close_chunk(); !r) return r;
  auto crc = parse_data_end(content_, at + kRecordPrefix);
  if (!crc) return std::unexpected(crc.error());
  if (*crc != 0 && *crc != data_crc_) {
    return bad(fmt::format("offset {}: data section CRC mismatch: DataEnd says {:#010x}, bytes 0..{} give {:#010x}", at,
                           *crc, at, data_crc_));
  }
  section_ = Section::kSummary;
  after_data_end_ = p.end();
  return {};
}

Expected<void> Verifier::message_index(const RecordPrefix& p) {
  const std::uint64_t at = p.offset;
  if (!open_chunk_) return bad(fmt::format("offset {}: a MessageIndex record that does not follow a chunk", at));
  auto mi = parse_message_index(content_, at + kRecordPrefix);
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

Expected<void> Verifier::chunk(const RecordPrefix& p) {
  const std::uint64_t at = p.offset;
  if (auto r = load_chunk(file_, at, p.end(), options_.max_chunk_uncompressed_bytes, scratch_, loaded_); !r) {
    return r;
  }
  crc_record(data_crc_, p, scratch_);
  const ChunkHeader& h = loaded_.header;
  OpenChunk open;
  open.offset = at;
  ChunkSpan span;
  auto r = for_each_chunk_record(loaded_.records, at,
                                 [&](std::uint8_t op, std::span<const std::byte> c, std::uint64_t rec) {
                                   return chunk_record(op, c, rec, open, span);
                                 });
  if (!r) return r;
  // The spec: start and end are the earliest and latest log times (0 for a chunk with none).
  if (span.count > 0 ? (span.lo != h.message_start_time_ns || span.hi != h.message_end_time_ns)
                     : (h.message_start_time_ns != 0 || h.message_end_time_ns != 0)) {
    return bad(fmt::format("offset {}: Chunk says its messages span {}..{}, they span {}..{}", at,
                           h.message_start_time_ns, h.message_end_time_ns, span.count ? span.lo : 0,
                           span.count ? span.hi : 0));
  }
  chunks_[at] = chunk_index_of(h, at, p.end() - at);
  ++report_.chunks;
  ++stats_.chunk_count;
  open_chunk_ = std::move(open);
  return {};
}

Expected<void> Verifier::chunk_record(std::uint8_t op, std::span<const std::byte> c, std::uint64_t rec,
                                      OpenChunk& open, ChunkSpan& span) {
  ++report_.records_by_opcode[op];
  const ChunkHeader& h = loaded_.header;
  switch (static_cast<Opcode>(op)) {
    case Opcode::kSchema: {
      auto s = parse_schema(c, rec + kRecordPrefix);
      if (!s) return std::unexpected(s.error());
      return add_schema(*s, rec);
    }
    case Opcode::kChannel: {
      auto ch = parse_channel(c, rec + kRecordPrefix);
      if (!ch) return std::unexpected(ch.error());
      return add_channel(*ch, rec);
    }
    case Opcode::kMessage: {
      auto m = parse_message(c, rec + kRecordPrefix);
      if (!m) return std::unexpected(m.error());
      if (!channels_.contains(m->channel_id)) {
        return bad(fmt::format("Message on channel {}, which no earlier Channel record defines", m->channel_id));
      }
      if (m->log_time_ns < h.message_start_time_ns || m->log_time_ns > h.message_end_time_ns) {
        return bad(fmt::format("Message log time {} outside the chunk's range {}..{}", m->log_time_ns,
                               h.message_start_time_ns, h.message_end_time_ns));
      }
      span.lo = std::min(span.lo, m->log_time_ns);
      span.hi = std::max(span.hi, m->log_time_ns);
      ++span.count;
      open.messages[m->channel_id].emplace_back(m->log_time_ns, rec);
      count_message(m->channel_id, m->log_time_ns);
      if (options_.on_message) {
        options_.on_message(
            MessageView{m->channel_id, m->sequence, m->log_time_ns, m->publish_time_ns, m->data, open.offset});
      }
      return {};
    }
    default:
      if (op >= 0x80) return {};
      return bad(fmt::format("a {} record (opcode {:#04x}) inside a chunk", opcode_name(op), op));
  }
}

}  // namespace detail

Expected<VerifyReport> verify(const std::filesystem::path& path, const VerifyOptions& options) {
  auto file = detail::File::open(path);
  if (!file) return std::unexpected(file.error());
  return detail::Verifier(std::move(*file), options).run();
}

}  // namespace vantage::mcap
