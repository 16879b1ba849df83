// verify(), the summary and the footer: each summary record a copy of, or an index to, what the
// data section holds, grouped by opcode where the SummaryOffset records say, and the footer's
// offsets, CRC and the Statistics record checked against the whole file.
#include "verifier.hpp"

namespace vantage::mcap::detail {

Expected<void> Verifier::summary_record(const RecordPrefix& p) {
  const std::uint64_t at = p.offset;
  if (auto r = read_content(p); !r) return r;
  crc_record(summary_crc_, p, content_);
  const auto op = static_cast<Opcode>(p.opcode);
  report_.has_summary = true;
  if (op == Opcode::kSummaryOffset) {
    if (!summary_offset_start_) summary_offset_start_ = at;
    section_ = Section::kSummaryOffsets;
    auto so = parse_summary_offset(content_, at + kRecordPrefix);
    if (!so) return std::unexpected(so.error());
    offsets_.push_back(*so);
    return {};
  }
  if (section_ == Section::kSummaryOffsets) {
    return bad(fmt::format("offset {}: a {} record after the SummaryOffset records", at, opcode_name(p.opcode)));
  }
  if (!summary_start_) summary_start_ = at;
  if (auto r = summary_group(p); !r) return r;
  switch (op) {
    case Opcode::kSchema:
    case Opcode::kChannel:
      return summary_definition(op, at);
    case Opcode::kChunkIndex:
      return summary_chunk_index(at);
    case Opcode::kAttachmentIndex:
    case Opcode::kMetadataIndex:
      return summary_record_index(op, at);
    case Opcode::kStatistics: {
      if (summary_stats_) return bad(fmt::format("offset {}: a second Statistics record", at));
      auto s = parse_statistics(content_, at + kRecordPrefix);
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

Expected<void> Verifier::summary_group(const RecordPrefix& p) {
  const std::uint64_t at = p.offset;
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
  return {};
}

Expected<void> Verifier::summary_definition(Opcode op, std::uint64_t at) {
  const std::uint64_t content_at = at + kRecordPrefix;
  if (op == Opcode::kSchema) {
    auto s = parse_schema(content_, content_at);
    if (!s) return std::unexpected(s.error());
    auto it = schemas_.find(s->id);
    if (it == schemas_.end() || !same(it->second, *s)) {
      return bad(fmt::format("offset {}: summary Schema {} is not a copy of a data section Schema", at, s->id));
    }
    summary_schemas_.insert(s->id);
    return {};
  }
  auto c = parse_channel(content_, content_at);
  if (!c) return std::unexpected(c.error());
  auto it = channels_.find(c->id);
  if (it == channels_.end() || !same(it->second, *c)) {
    return bad(fmt::format("offset {}: summary Channel {} is not a copy of a data section Channel", at, c->id));
  }
  summary_channels_.insert(c->id);
  return {};
}

Expected<void> Verifier::summary_chunk_index(std::uint64_t at) {
  auto c = parse_chunk_index(content_, at + kRecordPrefix);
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

Expected<void> Verifier::summary_record_index(Opcode op, std::uint64_t at) {
  const std::uint64_t content_at = at + kRecordPrefix;
  if (op == Opcode::kAttachmentIndex) {
    auto a = parse_attachment_index(content_, content_at);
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
  auto m = parse_metadata_index(content_, content_at);
  if (!m) return std::unexpected(m.error());
  auto it = metadata_.find(m->offset);
  if (it == metadata_.end() || it->second.length != m->length || it->second.name != m->name) {
    return bad(fmt::format("offset {}: MetadataIndex '{}' (offset {}) does not match a Metadata record", at, m->name,
                           m->offset));
  }
  indexed_metadata_.insert(m->offset);
  return {};
}

Expected<void> Verifier::footer(const RecordPrefix& p) {
  const std::uint64_t at = p.offset;
  if (section_ == Section::kData) return bad(fmt::format("offset {}: Footer without a DataEnd record before it", at));
  if (auto r = read_content(p); !r) return r;
  auto f = parse_footer(content_, at + kRecordPrefix);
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

  if (auto r = check_summary_place(*f, p); !r) return r;
  if (auto r = check_summary_coverage(); !r) return r;
  if (auto r = check_statistics(); !r) return r;
  report_.valid_end = size;
  footer_seen_ = true;
  return {};
}

/// The footer's summary offsets and CRC, and every group where the SummaryOffset records say.
Expected<void> Verifier::check_summary_place(const Footer& f, const RecordPrefix& p) {
  const std::uint64_t at = p.offset;
  const std::uint64_t want_start = summary_start_.value_or(0);
  const std::uint64_t want_offsets = summary_offset_start_.value_or(0);
  if (f.summary_start != want_start) {
    return bad(fmt::format("offset {}: Footer summary_start is {}, the summary starts at {}", at, f.summary_start,
                           want_start));
  }
  if (f.summary_offset_start != want_offsets) {
    return bad(fmt::format("offset {}: Footer summary_offset_start is {}, the SummaryOffset records start at {}", at,
                           f.summary_offset_start, want_offsets));
  }
  if (f.summary_crc != 0) {
    std::uint32_t crc = summary_crc_;
    crc = crc32(crc, std::span<const std::byte>(reinterpret_cast<const std::byte*>(&p.opcode), 1));
    crc = crc32(crc, std::span<const std::byte>(reinterpret_cast<const std::byte*>(&p.length), 8));
    crc = crc32(crc, std::span<const std::byte>(content_).first(16));
    if (crc != f.summary_crc) {
      return bad(fmt::format("offset {}: summary CRC mismatch: the Footer says {:#010x}, bytes {}..{} give {:#010x}",
                             after_data_end_, f.summary_crc, after_data_end_, at + kRecordPrefix + 16, crc));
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
  return {};
}

/// Every chunk, attachment and metadata record indexed once any of its kind is, with the
/// channels and schemas the chunk indexes need.
Expected<void> Verifier::check_summary_coverage() const {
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
  return {};
}

/// The Statistics record, when there is one, against the counts of the whole file.
Expected<void> Verifier::check_statistics() const {
  if (!summary_stats_) return {};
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
  return {};
}

}  // namespace vantage::mcap::detail
