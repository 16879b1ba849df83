#pragma once
// The MCAP records (https://mcap.dev/spec) as plain structs, shared by the writer and the reader.
// Times are nanoseconds (the spec leaves the epoch to the writer; Vantage uses the Unix epoch).

#include <cstddef>
#include <cstdint>
#include <map>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace vantage::mcap {

/// The 8 bytes at both ends of every MCAP file: 0x89 "MCAP" '0' "\r\n".
inline constexpr std::uint8_t kMagic[8] = {0x89, 'M', 'C', 'A', 'P', '0', '\r', '\n'};

enum class Opcode : std::uint8_t {
  kHeader = 0x01,
  kFooter = 0x02,
  kSchema = 0x03,
  kChannel = 0x04,
  kMessage = 0x05,
  kChunk = 0x06,
  kMessageIndex = 0x07,
  kChunkIndex = 0x08,
  kAttachment = 0x09,
  kAttachmentIndex = 0x0A,
  kStatistics = 0x0B,
  kMetadata = 0x0C,
  kMetadataIndex = 0x0D,
  kSummaryOffset = 0x0E,
  kDataEnd = 0x0F,
};

/// "Header", "Chunk", ... or "unknown".
std::string_view opcode_name(std::uint8_t opcode);

enum class Compression { kNone, kZstd, kLz4 };

/// The chunk's compression field: "", "zstd", "lz4".
std::string_view compression_name(Compression compression);
std::optional<Compression> parse_compression(std::string_view name);

struct Header {
  std::string profile;
  std::string library;
};

struct Schema {
  std::uint16_t id = 0;  ///< > 0 (0 means "no schema" in a Channel)
  std::string name;      ///< e.g. "vantage::msg::RangeImage"
  std::string encoding;  ///< e.g. "omgidl"
  std::vector<std::byte> data;
};

struct Channel {
  std::uint16_t id = 0;
  std::uint16_t schema_id = 0;
  std::string topic;
  std::string message_encoding;  ///< e.g. "cdr"
  std::map<std::string, std::string> metadata;
};

/// One message; `data` points into the reader's buffer and is valid during the callback only.
struct MessageView {
  std::uint16_t channel_id = 0;
  std::uint32_t sequence = 0;
  std::uint64_t log_time_ns = 0;
  std::uint64_t publish_time_ns = 0;
  std::span<const std::byte> data;
  std::uint64_t chunk_offset = 0;  ///< file offset of the chunk holding it (0 when not chunked)
};

struct ChunkIndex {
  std::uint64_t message_start_time_ns = 0;
  std::uint64_t message_end_time_ns = 0;
  std::uint64_t chunk_start_offset = 0;  ///< file offset of the Chunk record's opcode
  std::uint64_t chunk_length = 0;        ///< the whole record: opcode + length + content
  std::map<std::uint16_t, std::uint64_t> message_index_offsets;  ///< channel -> MessageIndex offset
  std::uint64_t message_index_length = 0;  ///< bytes of the MessageIndex records after the chunk
  std::string compression;
  std::uint64_t compressed_size = 0;    ///< bytes of the chunk's records field
  std::uint64_t uncompressed_size = 0;
};

struct AttachmentIndex {
  std::uint64_t offset = 0;  ///< file offset of the Attachment record
  std::uint64_t length = 0;  ///< the whole record
  std::uint64_t log_time_ns = 0;
  std::uint64_t create_time_ns = 0;
  std::uint64_t data_size = 0;
  std::string name;
  std::string media_type;
};

struct Attachment {
  std::uint64_t log_time_ns = 0;
  std::uint64_t create_time_ns = 0;
  std::string name;
  std::string media_type;
  std::vector<std::byte> data;
};

struct MetadataIndex {
  std::uint64_t offset = 0;  ///< file offset of the Metadata record
  std::uint64_t length = 0;  ///< the whole record
  std::string name;
};

struct Metadata {
  std::string name;
  std::map<std::string, std::string> metadata;
};

struct Statistics {
  std::uint64_t message_count = 0;
  std::uint16_t schema_count = 0;
  std::uint32_t channel_count = 0;
  std::uint32_t attachment_count = 0;
  std::uint32_t metadata_count = 0;
  std::uint32_t chunk_count = 0;
  std::uint64_t message_start_time_ns = 0;  ///< 0 when there are no messages
  std::uint64_t message_end_time_ns = 0;
  std::map<std::uint16_t, std::uint64_t> channel_message_counts;
};

}  // namespace vantage::mcap
