// Opening an MCAP file: the magic and Header, then the summary when the file ends with a Footer
// whose summary indexes every message, else a scan of the data section (reader_scan.cpp).
#include <algorithm>

#include "reader_impl.hpp"

namespace vantage::mcap {

using detail::bad;
using detail::Bytes;
using detail::File;
using detail::kRecordPrefix;

Expected<void> Reader::Impl::add_schema(Schema s, std::uint64_t at) {
  auto [it, added] = schemas.try_emplace(s.id, s);
  if (!added && (it->second.name != s.name || it->second.encoding != s.encoding || it->second.data != s.data)) {
    return bad(fmt::format("offset {}: Schema {} differs from an earlier Schema record with the same id", at, s.id));
  }
  return {};
}

Expected<void> Reader::Impl::add_channel(Channel c, std::uint64_t at) {
  auto [it, added] = channels.try_emplace(c.id, c);
  if (!added && (it->second.topic != c.topic || it->second.schema_id != c.schema_id ||
                 it->second.message_encoding != c.message_encoding || it->second.metadata != c.metadata)) {
    return bad(fmt::format("offset {}: Channel {} differs from an earlier Channel record with the same id", at, c.id));
  }
  return {};
}

Expected<void> Reader::Impl::open_indexed(const detail::Footer& footer, std::uint64_t footer_offset) {
  const std::uint64_t summary_end = footer.summary_offset_start != 0 ? footer.summary_offset_start : footer_offset;
  if (footer.summary_start < data_start || footer.summary_start > footer_offset) {
    return bad(fmt::format("offset {}: Footer: summary_start {} is outside the file's records ({}..{})", footer_offset,
                           footer.summary_start, data_start, footer_offset));
  }
  if (footer.summary_offset_start != 0 &&
      (footer.summary_offset_start < footer.summary_start || footer.summary_offset_start > footer_offset)) {
    return bad(fmt::format("offset {}: Footer: summary_offset_start {} is outside {}..{}", footer_offset,
                           footer.summary_offset_start, footer.summary_start, footer_offset));
  }
  // The summary, its offsets and the footer up to the CRC field, read once for the CRC and parsing.
  Bytes summary;
  const std::uint64_t crc_end = footer_offset + kRecordPrefix + 16;
  if (auto r = file.read(footer.summary_start, crc_end - footer.summary_start, summary); !r) return r;
  if (footer.summary_crc != 0) {
    const std::uint32_t actual = detail::crc32(0, summary);
    if (actual != footer.summary_crc) {
      return bad(fmt::format("offset {}: summary CRC mismatch: the footer (offset {}) says {:#010x}, bytes {}..{} give "
                             "{:#010x}",
                             footer.summary_start, footer_offset, footer.summary_crc, footer.summary_start, crc_end,
                             actual));
    }
  }
  std::uint64_t pos = footer.summary_start;
  while (pos < summary_end) {
    const std::size_t at = static_cast<std::size_t>(pos - footer.summary_start);
    if (summary_end - pos < kRecordPrefix) {
      return bad(fmt::format("offset {}: {} stray bytes at the end of the summary", pos, summary_end - pos));
    }
    const auto opcode = static_cast<std::uint8_t>(summary[at]);
    std::uint64_t length = 0;
    std::memcpy(&length, summary.data() + at + 1, 8);
    if (length > summary_end - pos - kRecordPrefix) {
      return bad(fmt::format("offset {}: {} record in the summary declares {} bytes, the summary has {} left", pos,
                             opcode_name(opcode), length, summary_end - pos - kRecordPrefix));
    }
    const auto content = std::span<const std::byte>(summary).subspan(at + kRecordPrefix, length);
    if (auto r = summary_record(opcode, content, pos, footer); !r) return r;
    pos += kRecordPrefix + length;
  }
  std::stable_sort(chunk_indexes.begin(), chunk_indexes.end(),
                   [](const ChunkIndex& a, const ChunkIndex& b) { return a.chunk_start_offset < b.chunk_start_offset; });
  data_limit = footer.summary_start;
  return {};
}

Expected<void> Reader::Impl::summary_record(std::uint8_t opcode, std::span<const std::byte> content, std::uint64_t pos,
                                            const detail::Footer& footer) {
  const std::uint64_t content_at = pos + kRecordPrefix;
  switch (static_cast<Opcode>(opcode)) {
    case Opcode::kSchema: {
      auto s = detail::parse_schema(content, content_at);
      if (!s) return std::unexpected(s.error());
      return add_schema(std::move(*s), pos);
    }
    case Opcode::kChannel: {
      auto c = detail::parse_channel(content, content_at);
      if (!c) return std::unexpected(c.error());
      return add_channel(std::move(*c), pos);
    }
    case Opcode::kChunkIndex: {
      auto c = detail::parse_chunk_index(content, content_at);
      if (!c) return std::unexpected(c.error());
      if (c->chunk_start_offset < data_start || c->chunk_length < kRecordPrefix ||
          c->chunk_length > footer.summary_start - std::min(footer.summary_start, c->chunk_start_offset)) {
        return bad(fmt::format("offset {}: ChunkIndex: chunk at {} of {} bytes lies outside the data section ({}..{})",
                               pos, c->chunk_start_offset, c->chunk_length, data_start, footer.summary_start));
      }
      chunk_indexes.push_back(std::move(*c));
      return {};
    }
    case Opcode::kAttachmentIndex: {
      auto a = detail::parse_attachment_index(content, content_at);
      if (!a) return std::unexpected(a.error());
      attachment_indexes.push_back(std::move(*a));
      return {};
    }
    case Opcode::kMetadataIndex: {
      auto m = detail::parse_metadata_index(content, content_at);
      if (!m) return std::unexpected(m.error());
      metadata_indexes.push_back(std::move(*m));
      return {};
    }
    case Opcode::kStatistics: {
      auto s = detail::parse_statistics(content, content_at);
      if (!s) return std::unexpected(s.error());
      statistics = std::move(*s);
      has_statistics_record = true;
      return {};
    }
    default:
      return {};  // other records may appear in future versions of the spec
  }
}

Expected<bool> Reader::Impl::read_header() {
  const std::uint64_t size = file.size();
  // A file cut inside its Header record holds nothing to recover; with recovery it opens empty.
  auto cut = [&](std::string reason) -> Expected<bool> {
    info.truncated = true;
    info.valid_end = 8;
    info.lost_bytes = size - 8;
    info.reason = std::move(reason);
    if (!options.allow_recovery) return bad(info.reason);
    data_start = data_limit = 8;
    return false;
  };
  Bytes b;
  if (size < 8) return bad(fmt::format("offset 0: {} bytes; an MCAP file starts with the 8-byte magic", size));
  if (auto e = file.read(0, 8, b); !e) return std::unexpected(e.error());
  if (!detail::is_magic(b)) return bad("offset 0: not an MCAP file (the first 8 bytes are not the MCAP magic)");
  if (size < 8 + kRecordPrefix) return cut(fmt::format("offset 8: the file ends {} bytes into the Header record", size - 8));
  auto hp = detail::read_prefix(file, 8);
  if (!hp) return std::unexpected(hp.error());
  if (hp->opcode != static_cast<std::uint8_t>(Opcode::kHeader)) {
    return bad(fmt::format("offset 8: the first record is opcode {:#04x} ({}), not a Header", hp->opcode,
                           opcode_name(hp->opcode)));
  }
  if (hp->length > size - 8 - kRecordPrefix) {
    info.lost_record_opcode = hp->opcode;
    return cut(fmt::format("offset 8: Header record declares {} bytes, the file ends {} bytes into it", hp->length,
                           size - 8 - kRecordPrefix));
  }
  if (auto e = file.read(8 + kRecordPrefix, hp->length, b); !e) return std::unexpected(e.error());
  auto parsed = detail::parse_header(b, 8 + kRecordPrefix);
  if (!parsed) return std::unexpected(parsed.error());
  header = std::move(*parsed);
  data_start = hp->end();
  return true;
}

Expected<bool> Reader::Impl::read_summary() {
  // A complete file ends with Footer + magic; then the summary is used.
  const std::uint64_t size = file.size();
  if (size < data_start + detail::kFooterRecord + 8) return false;
  Bytes b;
  if (auto e = file.read(size - 8, 8, b); !e) return std::unexpected(e.error());
  if (!detail::is_magic(b)) return false;
  const std::uint64_t footer_offset = size - 8 - detail::kFooterRecord;
  auto fp = detail::read_prefix(file, footer_offset);
  if (!fp) return std::unexpected(fp.error());
  if (fp->opcode != static_cast<std::uint8_t>(Opcode::kFooter) || fp->length != detail::kFooterContent) {
    return bad(fmt::format("offset {}: the file ends with the magic but no Footer record before it (opcode "
                           "{:#04x}, length {})",
                           footer_offset, fp->opcode, fp->length));
  }
  if (auto e = file.read(footer_offset + kRecordPrefix, detail::kFooterContent, b); !e) return std::unexpected(e.error());
  auto footer = detail::parse_footer(b, footer_offset + kRecordPrefix);
  if (!footer) return std::unexpected(footer.error());
  bool indexed = false;
  if (footer->summary_start != 0) {
    if (auto e = open_indexed(*footer, footer_offset); !e) return std::unexpected(e.error());
    // The summary must let a reader find every message: chunk indexes and statistics. Without
    // them (an unchunked writer, say) the data section is scanned instead.
    indexed = has_statistics_record && (!chunk_indexes.empty() || statistics.message_count == 0);
  }
  if (!indexed) {
    schemas.clear();
    channels.clear();
  }
  return indexed;
}

Reader::Reader(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Reader::Reader(Reader&&) noexcept = default;
Reader& Reader::operator=(Reader&&) noexcept = default;
Reader::~Reader() = default;

Expected<Reader> Reader::open(const std::filesystem::path& path, ReaderOptions options) {
  auto file = File::open(path);
  if (!file) return std::unexpected(file.error());
  auto impl = std::make_unique<Impl>(std::move(*file));
  Impl& r = *impl;
  r.options = options;
  r.info.file_size = r.file.size();
  auto header = r.read_header();
  if (!header) return r.error(header.error());
  if (!*header) return Reader(std::move(impl));
  auto indexed = r.read_summary();
  if (!indexed) return r.error(indexed.error());
  if (*indexed) {
    r.info.indexed = true;
    r.info.valid_end = r.file.size();
    return Reader(std::move(impl));
  }
  if (auto e = r.scan(); !e) return r.error(e.error());
  if (r.info.truncated && !options.allow_recovery) return r.error(r.info.reason);
  return Reader(std::move(impl));
}

const OpenInfo& Reader::info() const { return impl_->info; }
const Header& Reader::header() const { return impl_->header; }
const std::map<std::uint16_t, Schema>& Reader::schemas() const { return impl_->schemas; }
const std::map<std::uint16_t, Channel>& Reader::channels() const { return impl_->channels; }
const Statistics& Reader::statistics() const { return impl_->statistics; }
bool Reader::has_statistics_record() const { return impl_->has_statistics_record; }
const std::vector<ChunkIndex>& Reader::chunk_indexes() const { return impl_->chunk_indexes; }
const std::vector<AttachmentIndex>& Reader::attachment_indexes() const { return impl_->attachment_indexes; }
const std::vector<MetadataIndex>& Reader::metadata_indexes() const { return impl_->metadata_indexes; }

namespace {

/// Reads the whole record an index points at and checks its opcode and bounds.
Expected<void> read_indexed_record(const File& file, std::uint64_t offset, std::uint64_t length, std::uint64_t limit,
                                   Opcode opcode, Bytes& content) {
  if (length < kRecordPrefix || offset > limit || length > limit - offset) {
    return bad(fmt::format("offset {}: the index's record of {} bytes lies outside the data section (ends at {})",
                           offset, length, limit));
  }
  auto p = detail::read_prefix(file, offset);
  if (!p) return std::unexpected(p.error());
  if (p->opcode != static_cast<std::uint8_t>(opcode) || p->length != length - kRecordPrefix) {
    return bad(fmt::format("offset {}: the index points at a {} record of {} bytes, found opcode {:#04x} ({}) of {}",
                           offset, opcode_name(static_cast<std::uint8_t>(opcode)), length - kRecordPrefix, p->opcode,
                           opcode_name(p->opcode), p->length));
  }
  return file.read(offset + kRecordPrefix, p->length, content);
}

}  // namespace

Expected<Attachment> Reader::read_attachment(const AttachmentIndex& index) const {
  Bytes content;
  if (auto r = read_indexed_record(impl_->file, index.offset, index.length, impl_->data_limit, Opcode::kAttachment,
                                   content);
      !r) {
    return impl_->error(r.error());
  }
  auto a = detail::parse_attachment(content, index.offset + kRecordPrefix);
  if (!a) return impl_->error(a.error());
  return a;
}

Expected<Metadata> Reader::read_metadata(const MetadataIndex& index) const {
  Bytes content;
  if (auto r = read_indexed_record(impl_->file, index.offset, index.length, impl_->data_limit, Opcode::kMetadata,
                                   content);
      !r) {
    return impl_->error(r.error());
  }
  auto m = detail::parse_metadata(content, index.offset + kRecordPrefix);
  if (!m) return impl_->error(m.error());
  return m;
}

Expected<std::vector<Metadata>> Reader::read_all_metadata() const {
  std::vector<Metadata> out;
  for (const auto& index : impl_->metadata_indexes) {
    auto m = read_metadata(index);
    if (!m) return std::unexpected(m.error());
    out.push_back(std::move(*m));
  }
  return out;
}

}  // namespace vantage::mcap
