#pragma once
// What an open MCAP file holds (the index of its records, from the summary or from a scan), shared
// by the reader's parts: reader.cpp (open, the summary), reader_scan.cpp (the data section record
// by record) and reader_messages.cpp (messages merged in log time).

#include <cstdint>
#include <cstring>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "file.hpp"
#include "vantage/mcap/reader.hpp"

namespace vantage::mcap {

namespace detail {

/// Where messages come from: a chunk, or one message record outside chunks.
struct Source {
  std::uint64_t start_ns = 0;
  std::uint64_t end_ns = 0;
  std::uint64_t offset = 0;
  std::uint64_t length = 0;  // whole record
  bool chunk = true;
  const ChunkIndex* index = nullptr;
};

/// One pass over the data section (Reader::Impl::scan): where it is and its buffers.
struct ScanPass {
  std::uint64_t size = 0;
  std::uint64_t pos = 0;
  bool in_data = true;
  bool after_chunk = false;  // MessageIndex records right after a chunk belong to it
  Bytes content;
  Bytes scratch;
  LoadedChunk chunk;
};

}  // namespace detail

struct Reader::Impl {
  detail::File file;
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
  std::vector<detail::Source> loose;  // messages outside chunks (only found by a scan)

  explicit Impl(detail::File f) : file(std::move(f)) {}

  std::unexpected<Error> error(const Error& e) const { return std::unexpected(detail::in_file(file.path(), e)); }
  std::unexpected<Error> error(std::string message) const {
    return error(Error{ErrorCode::kInvalidArgument, std::move(message)});
  }

  Expected<void> add_schema(Schema s, std::uint64_t at);
  Expected<void> add_channel(Channel c, std::uint64_t at);

  // Opening (reader.cpp).
  /// The Header record after the magic; false when the file ends inside it (recorded in info).
  Expected<bool> read_header();
  /// The summary, when the file ends with Footer and magic and its summary indexes every message.
  Expected<bool> read_summary();
  Expected<void> open_indexed(const detail::Footer& footer, std::uint64_t footer_offset);
  Expected<void> summary_record(std::uint8_t opcode, std::span<const std::byte> content, std::uint64_t pos,
                                const detail::Footer& footer);

  // The scan (reader_scan.cpp).
  Expected<void> scan();
  void truncated(const detail::ScanPass& pass, std::string reason);
  Expected<bool> all_zero_from(std::uint64_t from) const;
  /// The next record's prefix, checked against the file; nullopt where the file ends early.
  Expected<std::optional<detail::RecordPrefix>> next_record(detail::ScanPass& pass);
  Expected<void> scan_record(const detail::RecordPrefix& record, detail::ScanPass& pass);
  Expected<void> scan_definition(const detail::RecordPrefix& record, detail::ScanPass& pass);
  Expected<void> scan_message(const detail::RecordPrefix& record, detail::ScanPass& pass);
  Expected<void> scan_chunk(const detail::RecordPrefix& record, detail::ScanPass& pass);
  Expected<void> chunk_record(std::uint8_t op, std::span<const std::byte> content, std::uint64_t at,
                              const ChunkIndex& index, std::uint64_t& count);
  Expected<void> scan_message_index(const detail::RecordPrefix& record, detail::ScanPass& pass, bool was_after_chunk);
  Expected<void> scan_attachment(const detail::RecordPrefix& record, detail::ScanPass& pass);
  Expected<void> scan_metadata(const detail::RecordPrefix& record, detail::ScanPass& pass);
  Expected<void> scan_footer(const detail::RecordPrefix& record, detail::ScanPass& pass);
};

}  // namespace vantage::mcap
