#pragma once
// Serialising and parsing each MCAP record's content (the bytes after opcode and length), CRC32,
// and chunk (de)compression. Shared by the writer, the reader and verify().

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "bytes.hpp"
#include "vantage/core/error.hpp"
#include "vantage/mcap/records.hpp"

namespace vantage::mcap::detail {

inline constexpr std::size_t kRecordPrefix = 9;  // opcode + uint64 length
inline constexpr std::uint64_t kFooterContent = 20;
inline constexpr std::uint64_t kFooterRecord = kRecordPrefix + kFooterContent;

/// Standard CRC-32 (zlib's), continued from `crc` (start at 0).
std::uint32_t crc32(std::uint32_t crc, std::span<const std::byte> data);

struct Footer {
  std::uint64_t summary_start = 0;
  std::uint64_t summary_offset_start = 0;
  std::uint32_t summary_crc = 0;
};

struct ChunkHeader {
  std::uint64_t message_start_time_ns = 0;
  std::uint64_t message_end_time_ns = 0;
  std::uint64_t uncompressed_size = 0;
  std::uint32_t uncompressed_crc = 0;
  std::string compression;
  std::uint64_t records_size = 0;
  std::uint64_t records_offset = 0;  ///< file offset of the records field's first byte
};

/// The ChunkIndex a chunk at `offset`, `length` bytes long, with header `h` is summarised by
/// (its message_index_offsets and length are the caller's: they follow the chunk).
inline ChunkIndex chunk_index_of(const ChunkHeader& h, std::uint64_t offset, std::uint64_t length) {
  ChunkIndex index;
  index.message_start_time_ns = h.message_start_time_ns;
  index.message_end_time_ns = h.message_end_time_ns;
  index.chunk_start_offset = offset;
  index.chunk_length = length;
  index.compression = h.compression;
  index.compressed_size = h.records_size;
  index.uncompressed_size = h.uncompressed_size;
  return index;
}

struct MessageIndexRecord {
  std::uint16_t channel_id = 0;
  std::vector<std::pair<std::uint64_t, std::uint64_t>> entries;  ///< (log time, offset in chunk)
};

struct SummaryOffset {
  std::uint8_t group_opcode = 0;
  std::uint64_t group_start = 0;
  std::uint64_t group_length = 0;
};

/// A message record's fields, data viewing into the parsed span.
struct MessageFields {
  std::uint16_t channel_id = 0;
  std::uint32_t sequence = 0;
  std::uint64_t log_time_ns = 0;
  std::uint64_t publish_time_ns = 0;
  std::span<const std::byte> data;
};

// Content serialisers (the caller wraps them in begin_record/end_record).
void put_header(Bytes& out, const Header& h);
void put_schema(Bytes& out, const Schema& s);
void put_channel(Bytes& out, const Channel& c);
void put_chunk_index(Bytes& out, const ChunkIndex& c);
void put_attachment_index(Bytes& out, const AttachmentIndex& a);
void put_metadata_index(Bytes& out, const MetadataIndex& m);
void put_statistics(Bytes& out, const Statistics& s);

// Content parsers. `at` is the file offset of the content's first byte; errors name the record
// and an offset. Unknown trailing fields are allowed (records may grow), except where noted.
Expected<Header> parse_header(std::span<const std::byte> content, std::uint64_t at);
Expected<Footer> parse_footer(std::span<const std::byte> content, std::uint64_t at);  ///< exactly 20 bytes
Expected<Schema> parse_schema(std::span<const std::byte> content, std::uint64_t at);
Expected<Channel> parse_channel(std::span<const std::byte> content, std::uint64_t at);
Expected<MessageFields> parse_message(std::span<const std::byte> content, std::uint64_t at);
/// The chunk's fixed fields; records_size is checked against the content, not read.
Expected<ChunkHeader> parse_chunk_header(std::span<const std::byte> content, std::uint64_t at);
Expected<MessageIndexRecord> parse_message_index(std::span<const std::byte> content, std::uint64_t at);
Expected<ChunkIndex> parse_chunk_index(std::span<const std::byte> content, std::uint64_t at);
/// Checks the CRC when it is not zero.
Expected<Attachment> parse_attachment(std::span<const std::byte> content, std::uint64_t at);
Expected<AttachmentIndex> parse_attachment_index(std::span<const std::byte> content, std::uint64_t at);
Expected<Metadata> parse_metadata(std::span<const std::byte> content, std::uint64_t at);
Expected<MetadataIndex> parse_metadata_index(std::span<const std::byte> content, std::uint64_t at);
Expected<Statistics> parse_statistics(std::span<const std::byte> content, std::uint64_t at);
Expected<SummaryOffset> parse_summary_offset(std::span<const std::byte> content, std::uint64_t at);
Expected<std::uint32_t> parse_data_end(std::span<const std::byte> content, std::uint64_t at);

/// Compresses `in` into `out` (replaced). kNone copies.
Expected<void> compress(Compression compression, int zstd_level, std::span<const std::byte> in, Bytes& out);
/// Decompresses a chunk's records into `out` (resized to exactly `uncompressed_size`), refusing a
/// size the compressed data cannot produce before allocating; checks the CRC when it is not zero.
/// `at` is the chunk record's offset, for errors.
Expected<void> decompress_chunk(const ChunkHeader& chunk, std::span<const std::byte> records, std::uint64_t at,
                                std::uint64_t max_uncompressed, Bytes& out);

}  // namespace vantage::mcap::detail
