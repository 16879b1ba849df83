#include "vantage/mcap/reader.hpp"

#include <algorithm>
#include <cstring>
#include <queue>

#include "file.hpp"

namespace vantage::mcap {

using detail::Bytes;
using detail::File;
using detail::kRecordPrefix;

namespace {

std::unexpected<Error> bad(std::string message) { return fail(ErrorCode::kInvalidArgument, std::move(message)); }

bool is_magic(std::span<const std::byte> b) {
  return b.size() == 8 && std::memcmp(b.data(), kMagic, 8) == 0;
}

/// Where messages come from: a chunk, or one message record outside chunks.
struct Source {
  std::uint64_t start_ns = 0;
  std::uint64_t end_ns = 0;
  std::uint64_t offset = 0;
  std::uint64_t length = 0;  // whole record
  bool chunk = true;
  const ChunkIndex* index = nullptr;
};

}  // namespace

struct Reader::Impl {
  File file;
  ReaderOptions options;
  OpenInfo info;
  Header header;
  std::uint64_t data_start = 0;  // after the Header record
  std::uint64_t data_limit = 0;  // records of the data section lie below it
  std::map<std::uint16_t, Schema> schemas;
  std::map<std::uint16_t, Channel> channels;
  Statistics statistics;
  bool has_statistics_record = false;
  std::vector<ChunkIndex> chunk_indexes;
  std::vector<AttachmentIndex> attachment_indexes;
  std::vector<MetadataIndex> metadata_indexes;
  std::vector<Source> loose;  // messages outside chunks (only found by a scan)

  explicit Impl(File f) : file(std::move(f)) {}

  std::unexpected<Error> error(const Error& e) const { return std::unexpected(detail::in_file(file.path(), e)); }
  std::unexpected<Error> error(std::string message) const {
    return error(Error{ErrorCode::kInvalidArgument, std::move(message)});
  }

  Expected<void> add_schema(Schema s, std::uint64_t at) {
    auto [it, added] = schemas.try_emplace(s.id, s);
    if (!added && (it->second.name != s.name || it->second.encoding != s.encoding || it->second.data != s.data)) {
      return bad(fmt::format("offset {}: Schema {} differs from an earlier Schema record with the same id", at, s.id));
    }
    return {};
  }
  Expected<void> add_channel(Channel c, std::uint64_t at) {
    auto [it, added] = channels.try_emplace(c.id, c);
    if (!added && (it->second.topic != c.topic || it->second.schema_id != c.schema_id ||
                   it->second.message_encoding != c.message_encoding || it->second.metadata != c.metadata)) {
      return bad(fmt::format("offset {}: Channel {} differs from an earlier Channel record with the same id", at, c.id));
    }
    return {};
  }

  Expected<void> open_indexed(const detail::Footer& footer, std::uint64_t footer_offset);
  Expected<void> scan();
};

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
    const std::uint64_t content_at = pos + kRecordPrefix;
    switch (static_cast<Opcode>(opcode)) {
      case Opcode::kSchema: {
        auto s = detail::parse_schema(content, content_at);
        if (!s) return std::unexpected(s.error());
        if (auto r = add_schema(std::move(*s), pos); !r) return r;
        break;
      }
      case Opcode::kChannel: {
        auto c = detail::parse_channel(content, content_at);
        if (!c) return std::unexpected(c.error());
        if (auto r = add_channel(std::move(*c), pos); !r) return r;
        break;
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
        break;
      }
      case Opcode::kAttachmentIndex: {
        auto a = detail::parse_attachment_index(content, content_at);
        if (!a) return std::unexpected(a.error());
        attachment_indexes.push_back(std::move(*a));
        break;
      }
      case Opcode::kMetadataIndex: {
        auto m = detail::parse_metadata_index(content, content_at);
        if (!m) return std::unexpected(m.error());
        metadata_indexes.push_back(std::move(*m));
        break;
      }
      case Opcode::kStatistics: {
        auto s = detail::parse_statistics(content, content_at);
        if (!s) return std::unexpected(s.error());
        statistics = std::move(*s);
        has_statistics_record = true;
        break;
      }
      default:
        break;  // other records may appear in future versions of the spec
    }
    pos += kRecordPrefix + length;
  }
  std::stable_sort(chunk_indexes.begin(), chunk_indexes.end(),
                   [](const ChunkIndex& a, const ChunkIndex& b) { return a.chunk_start_offset < b.chunk_start_offset; });
  data_limit = footer.summary_start;
  return {};
}

Expected<void> Reader::Impl::scan() {
  chunk_indexes.clear();
  attachment_indexes.clear();
  metadata_indexes.clear();
  loose.clear();
  statistics = Statistics{};
  has_statistics_record = false;
  const std::uint64_t size = file.size();
  std::uint64_t pos = data_start;
  bool in_data = true;
  bool after_chunk = false;  // MessageIndex records right after a chunk belong to it
  Bytes content;
  Bytes scratch;
  detail::LoadedChunk chunk;
  auto truncated = [&](std::string reason) {
    info.truncated = true;
    info.valid_end = pos;
    info.lost_bytes = size - pos;
    info.reason = std::move(reason);
  };
  auto all_zero_from = [&](std::uint64_t from) -> Expected<bool> {
    Bytes b;
    for (std::uint64_t p = from; p < size;) {
      const std::uint64_t n = std::min<std::uint64_t>(size - p, 1 << 20);
      if (auto r = file.read(p, n, b); !r) return std::unexpected(r.error());
      if (std::any_of(b.begin(), b.end(), [](std::byte x) { return x != std::byte{0}; })) return false;
      p += n;
    }
    return true;
  };
  while (true) {
    if (pos == size) {
      truncated(fmt::format("offset {}: the file ends after a complete record, without {}", pos,
                            in_data ? "DataEnd, summary and Footer" : "a Footer"));
      break;
    }
    const std::uint64_t left = size - pos;
    Bytes head;
    if (auto r = file.read(pos, std::min<std::uint64_t>(left, kRecordPrefix), head); !r) return r;
    if (head[0] == std::byte{0}) {
      // A zero-filled tail is what a power cut leaves: the size grew, the data never reached the disk.
      auto zero = all_zero_from(pos);
      if (!zero) return std::unexpected(zero.error());
      if (*zero) {
        truncated(fmt::format("offset {}: the last {} bytes are zeros (space whose data never reached the disk)", pos,
                              left));
        break;
      }
      return bad(fmt::format("offset {}: opcode 0x00 is not an MCAP record", pos));
    }
    if (left < kRecordPrefix) {
      info.lost_record_opcode = static_cast<std::uint8_t>(head[0]);
      truncated(fmt::format("offset {}: the file ends {} bytes into a record's 9-byte prefix", pos, left));
      break;
    }
    detail::RecordPrefix record;
    record.offset = pos;
    record.opcode = static_cast<std::uint8_t>(head[0]);
    std::memcpy(&record.length, head.data() + 1, 8);
    const detail::RecordPrefix* prefix = &record;
    const std::string_view name = opcode_name(prefix->opcode);
    if (prefix->length > left - kRecordPrefix) {
      info.lost_record_opcode = prefix->opcode;
      if (prefix->opcode == static_cast<std::uint8_t>(Opcode::kChunk) && left >= kRecordPrefix + 16) {
        Bytes times;
        if (auto r = file.read(pos + kRecordPrefix, 16, times); !r) return r;
        std::uint64_t t[2];
        std::memcpy(t, times.data(), 16);
        info.lost_chunk_start_ns = t[0];
        info.lost_chunk_end_ns = t[1];
      }
      truncated(fmt::format("offset {}: {} record declares {} bytes, the file ends {} bytes into it", pos, name,
                            prefix->length, left - kRecordPrefix));
      break;
    }
    if (prefix->length > options.max_record_bytes) {
      return bad(fmt::format("offset {}: {} record of {} bytes exceeds this reader's limit of {}", pos, name,
                             prefix->length, options.max_record_bytes));
    }
    const std::uint64_t content_at = pos + kRecordPrefix;
    const bool was_after_chunk = after_chunk;
    after_chunk = false;
    switch (static_cast<Opcode>(prefix->opcode)) {
      case Opcode::kHeader:
        return bad(fmt::format("offset {}: a second Header record", pos));
      case Opcode::kSchema:
      case Opcode::kChannel:
        if (!in_data) break;  // summary copies; the data section's records count
        if (auto r = file.read(content_at, prefix->length, content); !r) return r;
        if (prefix->opcode == static_cast<std::uint8_t>(Opcode::kSchema)) {
          auto s = detail::parse_schema(content, content_at);
          if (!s) return std::unexpected(s.error());
          if (auto r = add_schema(std::move(*s), pos); !r) return r;
        } else {
          auto c = detail::parse_channel(content, content_at);
          if (!c) return std::unexpected(c.error());
          if (auto r = add_channel(std::move(*c), pos); !r) return r;
        }
        break;
      case Opcode::kMessage: {
        if (!in_data) return bad(fmt::format("offset {}: a Message record after DataEnd", pos));
        if (auto r = file.read(content_at, prefix->length, content); !r) return r;
        auto m = detail::parse_message(content, content_at);
        if (!m) return std::unexpected(m.error());
        if (!channels.contains(m->channel_id)) {
          return bad(fmt::format("offset {}: Message on channel {}, which no earlier Channel record defines", pos,
                                 m->channel_id));
        }
        loose.push_back({m->log_time_ns, m->log_time_ns, pos, prefix->end() - pos, false, nullptr});
        Statistics& s = statistics;
        s.message_start_time_ns = s.message_count == 0 ? m->log_time_ns : std::min(s.message_start_time_ns, m->log_time_ns);
        s.message_end_time_ns = s.message_count == 0 ? m->log_time_ns : std::max(s.message_end_time_ns, m->log_time_ns);
        ++s.message_count;
        ++s.channel_message_counts[m->channel_id];
        break;
      }
      case Opcode::kChunk: {
        if (!in_data) return bad(fmt::format("offset {}: a Chunk record after DataEnd", pos));
        if (auto r = detail::load_chunk(file, pos, prefix->end(), options.max_chunk_uncompressed_bytes, scratch, chunk); !r) {
          return r;
        }
        ChunkIndex index;
        index.message_start_time_ns = chunk.header.message_start_time_ns;
        index.message_end_time_ns = chunk.header.message_end_time_ns;
        index.chunk_start_offset = pos;
        index.chunk_length = prefix->end() - pos;
        index.compression = chunk.header.compression;
        index.compressed_size = chunk.header.records_size;
        index.uncompressed_size = chunk.header.uncompressed_size;
        std::uint64_t count = 0;
        auto r = detail::for_each_chunk_record(
            chunk.records, pos, [&](std::uint8_t op, std::span<const std::byte> c, std::uint64_t at) -> Expected<void> {
              switch (static_cast<Opcode>(op)) {
                case Opcode::kSchema: {
                  auto s = detail::parse_schema(c, at + kRecordPrefix);
                  if (!s) return std::unexpected(s.error());
                  return add_schema(std::move(*s), at);
                }
                case Opcode::kChannel: {
                  auto ch = detail::parse_channel(c, at + kRecordPrefix);
                  if (!ch) return std::unexpected(ch.error());
                  return add_channel(std::move(*ch), at);
                }
                case Opcode::kMessage: {
                  auto m = detail::parse_message(c, at + kRecordPrefix);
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
            });
        if (!r) return r;
        if (count > 0) {
          Statistics& s = statistics;
          const bool first = s.message_count == 0;
          s.message_start_time_ns = first ? index.message_start_time_ns : std::min(s.message_start_time_ns, index.message_start_time_ns);
          s.message_end_time_ns = first ? index.message_end_time_ns : std::max(s.message_end_time_ns, index.message_end_time_ns);
          s.message_count += count;
        }
        ++statistics.chunk_count;
        chunk_indexes.push_back(std::move(index));
        after_chunk = true;
        break;
      }
      case Opcode::kMessageIndex:
        if (in_data && was_after_chunk && !chunk_indexes.empty()) {
          if (auto r = file.read(content_at, prefix->length, content); !r) return r;
          auto mi = detail::parse_message_index(content, content_at);
          if (!mi) return std::unexpected(mi.error());
          chunk_indexes.back().message_index_offsets[mi->channel_id] = pos;
          chunk_indexes.back().message_index_length += prefix->end() - pos;
          after_chunk = true;
        }
        break;
      case Opcode::kAttachment: {
        if (!in_data) return bad(fmt::format("offset {}: an Attachment record after DataEnd", pos));
        if (auto r = file.read(content_at, prefix->length, content); !r) return r;
        auto a = detail::parse_attachment(content, content_at);
        if (!a) return std::unexpected(a.error());
        attachment_indexes.push_back({pos, prefix->end() - pos, a->log_time_ns, a->create_time_ns, a->data.size(),
                                      a->name, a->media_type});
        ++statistics.attachment_count;
        break;
      }
      case Opcode::kMetadata: {
        if (!in_data) return bad(fmt::format("offset {}: a Metadata record after DataEnd", pos));
        if (auto r = file.read(content_at, prefix->length, content); !r) return r;
        auto m = detail::parse_metadata(content, content_at);
        if (!m) return std::unexpected(m.error());
        metadata_indexes.push_back({pos, prefix->end() - pos, m->name});
        ++statistics.metadata_count;
        break;
      }
      case Opcode::kDataEnd:
        if (!in_data) return bad(fmt::format("offset {}: a second DataEnd record", pos));
        in_data = false;
        data_limit = pos;
        break;
      case Opcode::kFooter: {
        if (auto r = file.read(content_at, prefix->length, content); !r) return r;
        if (auto f = detail::parse_footer(content, content_at); !f) return std::unexpected(f.error());
        const std::uint64_t end = prefix->end();
        if (size - end < 8) {
          pos = end;
          truncated(fmt::format("offset {}: the file ends {} bytes into the trailing magic", end, size - end));
          info.valid_end = end;
          break;
        }
        Bytes magic;
        if (auto r = file.read(end, 8, magic); !r) return r;
        if (!is_magic(magic)) return bad(fmt::format("offset {}: the bytes after the Footer are not the MCAP magic", end));
        if (end + 8 != size) return bad(fmt::format("offset {}: {} bytes after the trailing magic", end + 8, size - end - 8));
        info.valid_end = size;
        break;
      }
      default:
        break;  // summary records, and opcodes of newer spec versions or applications: skipped
    }
    if (prefix->opcode == static_cast<std::uint8_t>(Opcode::kFooter)) break;
    pos = prefix->end();
  }
  if (in_data) data_limit = info.truncated ? info.valid_end : pos;
  statistics.schema_count = static_cast<std::uint16_t>(schemas.size());
  statistics.channel_count = static_cast<std::uint32_t>(channels.size());
  return {};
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
  const std::uint64_t size = r.file.size();
  r.info.file_size = size;
  Bytes b;
  if (size < 8) return r.error(fmt::format("offset 0: {} bytes; an MCAP file starts with the 8-byte magic", size));
  if (auto e = r.file.read(0, 8, b); !e) return r.error(e.error());
  if (!is_magic(b)) return r.error("offset 0: not an MCAP file (the first 8 bytes are not the MCAP magic)");
  if (size < 8 + kRecordPrefix) {
    r.info.truncated = true;
    r.info.valid_end = 8;
    r.info.lost_bytes = size - 8;
    r.info.reason = fmt::format("offset 8: the file ends {} bytes into the Header record", size - 8);
    if (!options.allow_recovery) return r.error(r.info.reason);
    r.data_start = r.data_limit = 8;
    return Reader(std::move(impl));
  }
  auto hp = detail::read_prefix(r.file, 8);
  if (!hp) return r.error(hp.error());
  if (hp->opcode != static_cast<std::uint8_t>(Opcode::kHeader)) {
    return r.error(fmt::format("offset 8: the first record is opcode {:#04x} ({}), not a Header", hp->opcode,
                               opcode_name(hp->opcode)));
  }
  if (hp->length > size - 8 - kRecordPrefix) {
    r.info.truncated = true;
    r.info.valid_end = 8;
    r.info.lost_bytes = size - 8;
    r.info.lost_record_opcode = hp->opcode;
    r.info.reason = fmt::format("offset 8: Header record declares {} bytes, the file ends {} bytes into it",
                                hp->length, size - 8 - kRecordPrefix);
    if (!options.allow_recovery) return r.error(r.info.reason);
    r.data_start = r.data_limit = 8;
    return Reader(std::move(impl));
  }
  if (auto e = r.file.read(8 + kRecordPrefix, hp->length, b); !e) return r.error(e.error());
  auto header = detail::parse_header(b, 8 + kRecordPrefix);
  if (!header) return r.error(header.error());
  r.header = std::move(*header);
  r.data_start = hp->end();

  // A complete file ends with Footer + magic; then the summary is used.
  bool indexed = false;
  if (size >= r.data_start + detail::kFooterRecord + 8) {
    if (auto e = r.file.read(size - 8, 8, b); !e) return r.error(e.error());
    if (is_magic(b)) {
      const std::uint64_t footer_offset = size - 8 - detail::kFooterRecord;
      auto fp = detail::read_prefix(r.file, footer_offset);
      if (!fp) return r.error(fp.error());
      if (fp->opcode != static_cast<std::uint8_t>(Opcode::kFooter) || fp->length != detail::kFooterContent) {
        return r.error(fmt::format("offset {}: the file ends with the magic but no Footer record before it (opcode "
                                   "{:#04x}, length {})",
                                   footer_offset, fp->opcode, fp->length));
      }
      if (auto e = r.file.read(footer_offset + kRecordPrefix, detail::kFooterContent, b); !e) return r.error(e.error());
      auto footer = detail::parse_footer(b, footer_offset + kRecordPrefix);
      if (!footer) return r.error(footer.error());
      if (footer->summary_start != 0) {
        if (auto e = r.open_indexed(*footer, footer_offset); !e) return r.error(e.error());
        // The summary must let a reader find every message: chunk indexes and statistics. Without
        // them (an unchunked writer, say) the data section is scanned instead.
        indexed = r.has_statistics_record &&
                  (!r.chunk_indexes.empty() || r.statistics.message_count == 0);
      }
      if (!indexed) {
        r.schemas.clear();
        r.channels.clear();
      }
    }
  }
  if (indexed) {
    r.info.indexed = true;
    r.info.valid_end = size;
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

Expected<std::uint64_t> Reader::read_messages(const MessageCallback& callback, const ReadOptions& options) const {
  const Impl& r = *impl_;
  auto wanted = [&](std::uint16_t channel) { return options.channels.empty() || options.channels.contains(channel); };

  std::vector<Source> sources;
  for (const ChunkIndex& c : r.chunk_indexes) {
    if (c.message_end_time_ns < options.start_ns || c.message_start_time_ns > options.end_ns) continue;
    // An indexed chunk lists its channels; skip it when none is wanted.
    if (!options.channels.empty() && !c.message_index_offsets.empty() &&
        std::none_of(c.message_index_offsets.begin(), c.message_index_offsets.end(),
                     [&](const auto& kv) { return options.channels.contains(kv.first); })) {
      continue;
    }
    sources.push_back({c.message_start_time_ns, c.message_end_time_ns, c.chunk_start_offset, c.chunk_length, true, &c});
  }
  for (const Source& s : r.loose) {
    if (s.start_ns >= options.start_ns && s.start_ns <= options.end_ns) sources.push_back(s);
  }
  std::stable_sort(sources.begin(), sources.end(), [](const Source& a, const Source& b) {
    return a.start_ns != b.start_ns ? a.start_ns < b.start_ns : a.offset < b.offset;
  });

  struct Pending {
    std::uint64_t log_time_ns;
    std::uint64_t source_offset;
    std::uint64_t record_offset;  // inside the source's buffer
    std::uint64_t chunk_offset;   // 0 for a message outside chunks
    std::size_t buffer;
    std::uint16_t channel_id;
    std::uint32_t sequence;
    std::uint64_t publish_time_ns;
    std::size_t data_at;
    std::size_t data_size;
  };
  auto later = [](const Pending& a, const Pending& b) {
    if (a.log_time_ns != b.log_time_ns) return a.log_time_ns > b.log_time_ns;
    if (a.source_offset != b.source_offset) return a.source_offset > b.source_offset;
    return a.record_offset > b.record_offset;
  };
  std::priority_queue<Pending, std::vector<Pending>, decltype(later)> heap(later);
  struct Buffer {
    Bytes bytes;
    std::uint64_t left = 0;
  };
  std::map<std::size_t, Buffer> buffers;
  std::size_t next_buffer = 0;
  Bytes scratch;

  auto load = [&](const Source& s) -> Expected<void> {
    const std::size_t id = next_buffer++;
    Buffer& buf = buffers[id];
    auto push = [&](std::span<const std::byte> content, std::uint64_t record_at, std::uint64_t content_at,
                    std::uint64_t lo, std::uint64_t hi) -> Expected<void> {
      auto m = detail::parse_message(content, content_at);
      if (!m) return std::unexpected(m.error());
      if (!r.channels.contains(m->channel_id)) {
        return bad(fmt::format("Message on channel {}, which the file's Channel records do not define", m->channel_id));
      }
      // A message outside its chunk's declared range would come out of order: refuse the chunk.
      if (m->log_time_ns < lo || m->log_time_ns > hi) {
        return bad(fmt::format("Message log time {} outside the chunk's range {}..{}", m->log_time_ns, lo, hi));
      }
      if (!wanted(m->channel_id) || m->log_time_ns < options.start_ns || m->log_time_ns > options.end_ns) return {};
      const auto data_at = static_cast<std::size_t>(m->data.data() - buf.bytes.data());
      heap.push({m->log_time_ns, s.offset, record_at, s.chunk ? s.offset : 0, id, m->channel_id, m->sequence, m->publish_time_ns, data_at,
                 m->data.size()});
      ++buf.left;
      return {};
    };
    if (s.chunk) {
      detail::LoadedChunk chunk;
      if (auto e = detail::load_chunk(r.file, s.offset, r.data_limit, r.options.max_chunk_uncompressed_bytes, scratch,
                                      chunk);
          !e) {
        return e;
      }
      if (s.index && (chunk.header.message_start_time_ns != s.index->message_start_time_ns ||
                      chunk.header.message_end_time_ns != s.index->message_end_time_ns)) {
        return bad(fmt::format("offset {}: the Chunk's time range {}..{} differs from its ChunkIndex's {}..{}", s.offset,
                               chunk.header.message_start_time_ns, chunk.header.message_end_time_ns,
                               s.index->message_start_time_ns, s.index->message_end_time_ns));
      }
      buf.bytes = std::move(chunk.records);
      auto e = detail::for_each_chunk_record(
          buf.bytes, s.offset, [&](std::uint8_t op, std::span<const std::byte> c, std::uint64_t at) -> Expected<void> {
            if (op != static_cast<std::uint8_t>(Opcode::kMessage)) return {};
            return push(c, at, at + kRecordPrefix, s.start_ns, s.end_ns);
          });
      if (!e) return e;
    } else {
      if (auto e = r.file.read(s.offset, s.length, buf.bytes); !e) return e;
      if (auto e = push(std::span<const std::byte>(buf.bytes).subspan(kRecordPrefix), 0, s.offset + kRecordPrefix,
                        s.start_ns, s.end_ns);
          !e) {
        return e;
      }
    }
    if (buf.left == 0) buffers.erase(id);
    return {};
  };

  std::uint64_t delivered = 0;
  std::size_t next = 0;
  while (true) {
    // Every source that may hold a message at or before the earliest pending one is loaded first:
    // no unloaded source starts earlier, so the heap's top is the next message in log time.
    while (next < sources.size() && (heap.empty() || sources[next].start_ns <= heap.top().log_time_ns)) {
      if (auto e = load(sources[next]); !e) return r.error(e.error());
      ++next;
    }
    if (heap.empty()) break;
    const Pending p = heap.top();
    heap.pop();
    Buffer& buf = buffers.at(p.buffer);
    MessageView view;
    view.channel_id = p.channel_id;
    view.sequence = p.sequence;
    view.log_time_ns = p.log_time_ns;
    view.publish_time_ns = p.publish_time_ns;
    view.data = std::span<const std::byte>(buf.bytes).subspan(p.data_at, p.data_size);
    view.chunk_offset = p.chunk_offset;
    ++delivered;
    const bool go_on = callback(view);
    if (--buf.left == 0) buffers.erase(p.buffer);
    if (!go_on) break;
  }
  return delivered;
}

}  // namespace vantage::mcap
