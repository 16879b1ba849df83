#include "format.hpp"

#include <zlib.h>
#include <zstd.h>
#include <lz4frame.h>

#include <algorithm>
#include <limits>
#include <memory>

namespace vantage::mcap::detail {
namespace {

std::unexpected<Error> bad(std::string message) { return fail(ErrorCode::kInvalidArgument, std::move(message)); }

/// A parsed record's cursor error, prefixed with the record's name.
std::unexpected<Error> cursor_error(std::string_view record, const Cursor& c) {
  return bad(fmt::format("{} record: {}", record, c.error()));
}

}  // namespace

std::uint32_t crc32(std::uint32_t crc, std::span<const std::byte> data) {
  // zlib's length is uInt: feed large spans in pieces.
  const auto* p = reinterpret_cast<const Bytef*>(data.data());
  std::size_t left = data.size();
  uLong c = crc;
  while (left > 0) {
    const auto n = static_cast<uInt>(std::min<std::size_t>(left, std::size_t{1} << 30));
    c = ::crc32(c, p, n);
    p += n;
    left -= n;
  }
  return static_cast<std::uint32_t>(c);
}

void put_header(Bytes& out, const Header& h) {
  put_string(out, h.profile);
  put_string(out, h.library);
}

void put_schema(Bytes& out, const Schema& s) {
  put<std::uint16_t>(out, s.id);
  put_string(out, s.name);
  put_string(out, s.encoding);
  put<std::uint32_t>(out, static_cast<std::uint32_t>(s.data.size()));
  put_raw(out, s.data.data(), s.data.size());
}

void put_channel(Bytes& out, const Channel& c) {
  put<std::uint16_t>(out, c.id);
  put<std::uint16_t>(out, c.schema_id);
  put_string(out, c.topic);
  put_string(out, c.message_encoding);
  put_string_map(out, c.metadata);
}

void put_chunk_index(Bytes& out, const ChunkIndex& c) {
  put<std::uint64_t>(out, c.message_start_time_ns);
  put<std::uint64_t>(out, c.message_end_time_ns);
  put<std::uint64_t>(out, c.chunk_start_offset);
  put<std::uint64_t>(out, c.chunk_length);
  put<std::uint32_t>(out, static_cast<std::uint32_t>(c.message_index_offsets.size() * 10));
  for (const auto& [channel, offset] : c.message_index_offsets) {
    put<std::uint16_t>(out, channel);
    put<std::uint64_t>(out, offset);
  }
  put<std::uint64_t>(out, c.message_index_length);
  put_string(out, c.compression);
  put<std::uint64_t>(out, c.compressed_size);
  put<std::uint64_t>(out, c.uncompressed_size);
}

void put_attachment_index(Bytes& out, const AttachmentIndex& a) {
  put<std::uint64_t>(out, a.offset);
  put<std::uint64_t>(out, a.length);
  put<std::uint64_t>(out, a.log_time_ns);
  put<std::uint64_t>(out, a.create_time_ns);
  put<std::uint64_t>(out, a.data_size);
  put_string(out, a.name);
  put_string(out, a.media_type);
}

void put_metadata_index(Bytes& out, const MetadataIndex& m) {
  put<std::uint64_t>(out, m.offset);
  put<std::uint64_t>(out, m.length);
  put_string(out, m.name);
}

void put_statistics(Bytes& out, const Statistics& s) {
  put<std::uint64_t>(out, s.message_count);
  put<std::uint16_t>(out, s.schema_count);
  put<std::uint32_t>(out, s.channel_count);
  put<std::uint32_t>(out, s.attachment_count);
  put<std::uint32_t>(out, s.metadata_count);
  put<std::uint32_t>(out, s.chunk_count);
  put<std::uint64_t>(out, s.message_start_time_ns);
  put<std::uint64_t>(out, s.message_end_time_ns);
  put<std::uint32_t>(out, static_cast<std::uint32_t>(s.channel_message_counts.size() * 10));
  for (const auto& [channel, count] : s.channel_message_counts) {
    put<std::uint16_t>(out, channel);
    put<std::uint64_t>(out, count);
  }
}

Expected<Header> parse_header(std::span<const std::byte> content, std::uint64_t at) {
  Cursor c(content, at);
  Header h;
  h.profile = c.string("profile");
  h.library = c.string("library");
  if (!c.ok()) return cursor_error("Header", c);
  return h;
}

Expected<Footer> parse_footer(std::span<const std::byte> content, std::uint64_t at) {
  if (content.size() != kFooterContent) {
    return bad(fmt::format("offset {}: Footer record: length {}, the spec's footer has exactly {}", at - 8,
                           content.size(), kFooterContent));
  }
  Cursor c(content, at);
  Footer f;
  f.summary_start = c.u64("summary_start");
  f.summary_offset_start = c.u64("summary_offset_start");
  f.summary_crc = c.u32("summary_crc");
  return f;
}

Expected<Schema> parse_schema(std::span<const std::byte> content, std::uint64_t at) {
  Cursor c(content, at);
  Schema s;
  s.id = c.u16("id");
  s.name = c.string("name");
  s.encoding = c.string("encoding");
  const std::uint32_t size = c.u32("data");
  auto data = c.bytes(size, "data");
  if (!c.ok()) return cursor_error("Schema", c);
  if (s.id == 0) return bad(fmt::format("offset {}: Schema record: id 0 (the spec reserves it for 'no schema')", at));
  s.data.assign(data.begin(), data.end());
  return s;
}

Expected<Channel> parse_channel(std::span<const std::byte> content, std::uint64_t at) {
  Cursor c(content, at);
  Channel ch;
  ch.id = c.u16("id");
  ch.schema_id = c.u16("schema_id");
  ch.topic = c.string("topic");
  ch.message_encoding = c.string("message_encoding");
  ch.metadata = c.string_map("metadata");
  if (!c.ok()) return cursor_error("Channel", c);
  return ch;
}

Expected<MessageFields> parse_message(std::span<const std::byte> content, std::uint64_t at) {
  Cursor c(content, at);
  MessageFields m;
  m.channel_id = c.u16("channel_id");
  m.sequence = c.u32("sequence");
  m.log_time_ns = c.u64("log_time");
  m.publish_time_ns = c.u64("publish_time");
  if (!c.ok()) return cursor_error("Message", c);
  m.data = c.rest();
  return m;
}

Expected<ChunkHeader> parse_chunk_header(std::span<const std::byte> content, std::uint64_t at) {
  Cursor c(content, at);
  ChunkHeader h;
  h.message_start_time_ns = c.u64("message_start_time");
  h.message_end_time_ns = c.u64("message_end_time");
  h.uncompressed_size = c.u64("uncompressed_size");
  h.uncompressed_crc = c.u32("uncompressed_crc");
  h.compression = c.string("compression");
  h.records_size = c.u64("records");
  h.records_offset = c.file_offset();
  if (c.ok() && h.records_size > c.remaining()) {
    return bad(fmt::format("offset {}: Chunk record: records field declares {} bytes, the record holds {}",
                           c.file_offset() - 8, h.records_size, c.remaining()));
  }
  if (!c.ok()) return cursor_error("Chunk", c);
  if (h.message_start_time_ns > h.message_end_time_ns) {
    return bad(fmt::format("offset {}: Chunk record: message_start_time {} after message_end_time {}", at,
                           h.message_start_time_ns, h.message_end_time_ns));
  }
  return h;
}

Expected<MessageIndexRecord> parse_message_index(std::span<const std::byte> content, std::uint64_t at) {
  Cursor c(content, at);
  MessageIndexRecord m;
  m.channel_id = c.u16("channel_id");
  Cursor g = c.group("records");
  if (c.ok() && g.remaining() % 16 != 0) {
    return bad(fmt::format("offset {}: MessageIndex record: records array of {} bytes is not a whole number of "
                           "16-byte (timestamp, offset) entries",
                           at + 2, g.remaining()));
  }
  m.entries.reserve(g.remaining() / 16);
  while (c.ok() && g.remaining() > 0) {
    const std::uint64_t t = g.u64("records.log_time");
    const std::uint64_t o = g.u64("records.offset");
    m.entries.emplace_back(t, o);
  }
  if (!c.ok()) return cursor_error("MessageIndex", c);
  return m;
}

Expected<ChunkIndex> parse_chunk_index(std::span<const std::byte> content, std::uint64_t at) {
  Cursor c(content, at);
  ChunkIndex ci;
  ci.message_start_time_ns = c.u64("message_start_time");
  ci.message_end_time_ns = c.u64("message_end_time");
  ci.chunk_start_offset = c.u64("chunk_start_offset");
  ci.chunk_length = c.u64("chunk_length");
  ci.message_index_offsets = c.u16_u64_map("message_index_offsets");
  ci.message_index_length = c.u64("message_index_length");
  ci.compression = c.string("compression");
  ci.compressed_size = c.u64("compressed_size");
  ci.uncompressed_size = c.u64("uncompressed_size");
  if (!c.ok()) return cursor_error("ChunkIndex", c);
  if (ci.message_start_time_ns > ci.message_end_time_ns) {
    return bad(fmt::format("offset {}: ChunkIndex record: message_start_time {} after message_end_time {}", at,
                           ci.message_start_time_ns, ci.message_end_time_ns));
  }
  return ci;
}

Expected<Attachment> parse_attachment(std::span<const std::byte> content, std::uint64_t at) {
  Cursor c(content, at);
  Attachment a;
  a.log_time_ns = c.u64("log_time");
  a.create_time_ns = c.u64("create_time");
  a.name = c.string("name");
  a.media_type = c.string("media_type");
  const std::uint64_t size = c.u64("data");
  auto data = c.bytes(size, "data");
  const std::size_t crc_end = c.pos();
  const std::uint32_t crc = c.u32("crc");
  if (!c.ok()) return cursor_error("Attachment", c);
  if (crc != 0) {
    const std::uint32_t actual = crc32(0, content.first(crc_end));
    if (actual != crc) {
      return bad(fmt::format("offset {}: Attachment record '{}': CRC mismatch: the record says {:#010x}, its bytes "
                             "give {:#010x}",
                             at - kRecordPrefix, a.name, crc, actual));
    }
  }
  a.data.assign(data.begin(), data.end());
  return a;
}

Expected<AttachmentIndex> parse_attachment_index(std::span<const std::byte> content, std::uint64_t at) {
  Cursor c(content, at);
  AttachmentIndex a;
  a.offset = c.u64("offset");
  a.length = c.u64("length");
  a.log_time_ns = c.u64("log_time");
  a.create_time_ns = c.u64("create_time");
  a.data_size = c.u64("data_size");
  a.name = c.string("name");
  a.media_type = c.string("media_type");
  if (!c.ok()) return cursor_error("AttachmentIndex", c);
  return a;
}

Expected<Metadata> parse_metadata(std::span<const std::byte> content, std::uint64_t at) {
  Cursor c(content, at);
  Metadata m;
  m.name = c.string("name");
  m.metadata = c.string_map("metadata");
  if (!c.ok()) return cursor_error("Metadata", c);
  return m;
}

Expected<MetadataIndex> parse_metadata_index(std::span<const std::byte> content, std::uint64_t at) {
  Cursor c(content, at);
  MetadataIndex m;
  m.offset = c.u64("offset");
  m.length = c.u64("length");
  m.name = c.string("name");
  if (!c.ok()) return cursor_error("MetadataIndex", c);
  return m;
}

Expected<Statistics> parse_statistics(std::span<const std::byte> content, std::uint64_t at) {
  Cursor c(content, at);
  Statistics s;
  s.message_count = c.u64("message_count");
  s.schema_count = c.u16("schema_count");
  s.channel_count = c.u32("channel_count");
  s.attachment_count = c.u32("attachment_count");
  s.metadata_count = c.u32("metadata_count");
  s.chunk_count = c.u32("chunk_count");
  s.message_start_time_ns = c.u64("message_start_time");
  s.message_end_time_ns = c.u64("message_end_time");
  s.channel_message_counts = c.u16_u64_map("channel_message_counts");
  if (!c.ok()) return cursor_error("Statistics", c);
  return s;
}

Expected<SummaryOffset> parse_summary_offset(std::span<const std::byte> content, std::uint64_t at) {
  Cursor c(content, at);
  SummaryOffset s;
  s.group_opcode = c.u8("group_opcode");
  s.group_start = c.u64("group_start");
  s.group_length = c.u64("group_length");
  if (!c.ok()) return cursor_error("SummaryOffset", c);
  return s;
}

Expected<std::uint32_t> parse_data_end(std::span<const std::byte> content, std::uint64_t at) {
  Cursor c(content, at);
  const std::uint32_t crc = c.u32("data_section_crc");
  if (!c.ok()) return cursor_error("DataEnd", c);
  return crc;
}

Expected<void> compress(Compression compression, int zstd_level, std::span<const std::byte> in, Bytes& out) {
  switch (compression) {
    case Compression::kNone:
      out.assign(in.begin(), in.end());
      return {};
    case Compression::kZstd: {
      // One context per thread, reused: creating one per chunk costs more than compressing at level 1.
      thread_local std::unique_ptr<ZSTD_CCtx, decltype(&ZSTD_freeCCtx)> ctx(ZSTD_createCCtx(), &ZSTD_freeCCtx);
      out.resize(ZSTD_compressBound(in.size()));
      const std::size_t n = ZSTD_compressCCtx(ctx.get(), out.data(), out.size(), in.data(), in.size(), zstd_level);
      if (ZSTD_isError(n)) return fail(ErrorCode::kFailed, fmt::format("zstd compression failed: {}", ZSTD_getErrorName(n)));
      out.resize(n);
      return {};
    }
    case Compression::kLz4: {
      LZ4F_preferences_t prefs{};
      prefs.frameInfo.contentSize = in.size();  // lets a reader check the size before it allocates
      out.resize(LZ4F_compressFrameBound(in.size(), &prefs));
      const std::size_t n = LZ4F_compressFrame(out.data(), out.size(), in.data(), in.size(), &prefs);
      if (LZ4F_isError(n)) return fail(ErrorCode::kFailed, fmt::format("lz4 compression failed: {}", LZ4F_getErrorName(n)));
      out.resize(n);
      return {};
    }
  }
  return fail(ErrorCode::kInvalidArgument, "unknown compression");
}

namespace {

/// zstd frames, whose declared sizes must add up to the chunk's before anything is allocated.
Expected<void> decompress_zstd(const ChunkHeader& chunk, std::span<const std::byte> records, std::uint64_t at, Bytes& out) {
  // The frames' declared sizes, summed (the stable API's version of ZSTD_findDecompressedSize).
  unsigned long long size = 0;
  for (std::size_t p = 0; p < records.size();) {
    const auto frame = records.subspan(p);
    const unsigned long long n = ZSTD_getFrameContentSize(frame.data(), frame.size());
    const std::size_t frame_size = ZSTD_findFrameCompressedSize(frame.data(), frame.size());
    if (n == ZSTD_CONTENTSIZE_ERROR || ZSTD_isError(frame_size)) {
      return bad(fmt::format("offset {}: Chunk record: records are not valid zstd frames (at compressed byte {})", at, p));
    }
    if (n == ZSTD_CONTENTSIZE_UNKNOWN || size == ZSTD_CONTENTSIZE_UNKNOWN) {
      size = ZSTD_CONTENTSIZE_UNKNOWN;
    } else {
      size += n;
    }
    p += frame_size;
  }
  if (size != ZSTD_CONTENTSIZE_UNKNOWN && size != chunk.uncompressed_size) {
    return bad(fmt::format("offset {}: Chunk record: zstd frames hold {} bytes, uncompressed_size says {}", at, size,
                           chunk.uncompressed_size));
  }
  out.resize(chunk.uncompressed_size);
  thread_local std::unique_ptr<ZSTD_DCtx, decltype(&ZSTD_freeDCtx)> ctx(ZSTD_createDCtx(), &ZSTD_freeDCtx);
  const std::size_t n = ZSTD_decompressDCtx(ctx.get(), out.data(), out.size(), records.data(), records.size());
  if (ZSTD_isError(n)) {
    return bad(fmt::format("offset {}: Chunk record: zstd decompression failed: {}", at, ZSTD_getErrorName(n)));
  }
  if (n != chunk.uncompressed_size) {
    return bad(fmt::format("offset {}: Chunk record: decompressed to {} bytes, uncompressed_size says {}", at, n,
                           chunk.uncompressed_size));
  }
  return {};
}

/// lz4 frames, possibly concatenated.
Expected<void> decompress_lz4(const ChunkHeader& chunk, std::span<const std::byte> records, std::uint64_t at, Bytes& out) {
  // An LZ4 frame expands at most ~255x: a larger claim is a bad length, refused before allocating.
  if (chunk.uncompressed_size > records.size() * 256 + 65536) {
    return bad(fmt::format("offset {}: Chunk record: uncompressed_size {} is more than {} lz4 bytes can hold", at,
                           chunk.uncompressed_size, records.size()));
  }
  LZ4F_dctx* raw = nullptr;
  if (LZ4F_isError(LZ4F_createDecompressionContext(&raw, LZ4F_VERSION))) {
    return fail(ErrorCode::kFailed, "lz4: cannot create a decompression context");
  }
  std::unique_ptr<LZ4F_dctx, decltype(&LZ4F_freeDecompressionContext)> ctx(raw, &LZ4F_freeDecompressionContext);
  out.resize(chunk.uncompressed_size);
  std::size_t in_pos = 0;
  std::size_t out_pos = 0;
  while (in_pos < records.size()) {
    std::size_t in_n = records.size() - in_pos;
    std::size_t out_n = out.size() - out_pos;
    const std::size_t r = LZ4F_decompress(ctx.get(), out.data() + out_pos, &out_n, records.data() + in_pos, &in_n,
                                          nullptr);
    if (LZ4F_isError(r)) {
      return bad(fmt::format("offset {}: Chunk record: lz4 decompression failed at compressed byte {}: {}", at,
                             in_pos, LZ4F_getErrorName(r)));
    }
    in_pos += in_n;
    out_pos += out_n;
    if (in_n == 0 && out_n == 0) {
      return bad(fmt::format("offset {}: Chunk record: lz4 data decompresses to more than uncompressed_size {}", at,
                             chunk.uncompressed_size));
    }
    if (r == 0 && in_pos < records.size()) {
      // A frame ended; another may follow (concatenated frames are valid lz4).
      LZ4F_resetDecompressionContext(ctx.get());
    }
  }
  if (out_pos != chunk.uncompressed_size) {
    return bad(fmt::format("offset {}: Chunk record: lz4 data decompressed to {} bytes, uncompressed_size says {}", at,
                           out_pos, chunk.uncompressed_size));
  }
  return {};
}

}  // namespace

Expected<void> decompress_chunk(const ChunkHeader& chunk, std::span<const std::byte> records, std::uint64_t at,
                                std::uint64_t max_uncompressed, Bytes& out) {
  const auto compression = parse_compression(chunk.compression);
  if (!compression) {
    return bad(fmt::format("offset {}: Chunk record: unknown compression '{}' (this reader knows '', zstd, lz4)", at,
                           chunk.compression));
  }
  if (chunk.uncompressed_size > max_uncompressed) {
    return bad(fmt::format("offset {}: Chunk record: uncompressed_size {} exceeds this reader's limit of {} bytes", at,
                           chunk.uncompressed_size, max_uncompressed));
  }
  switch (*compression) {
    case Compression::kNone:
      if (records.size() != chunk.uncompressed_size) {
        return bad(fmt::format("offset {}: Chunk record: uncompressed chunk holds {} bytes of records, uncompressed_size "
                               "says {}",
                               at, records.size(), chunk.uncompressed_size));
      }
      out.assign(records.begin(), records.end());
      break;
    case Compression::kZstd:
      if (auto r = decompress_zstd(chunk, records, at, out); !r) return r;
      break;
    case Compression::kLz4:
      if (auto r = decompress_lz4(chunk, records, at, out); !r) return r;
      break;
  }
  if (chunk.uncompressed_crc != 0) {
    const std::uint32_t actual = crc32(0, out);
    if (actual != chunk.uncompressed_crc) {
      return bad(fmt::format("offset {}: Chunk record: CRC mismatch: the chunk says {:#010x}, its decompressed records "
                             "give {:#010x}",
                             at, chunk.uncompressed_crc, actual));
    }
  }
  return {};
}

}  // namespace vantage::mcap::detail
