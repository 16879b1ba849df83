#pragma once
// An MCAP reader. Indexed mode (a file with a valid footer and summary) reads the summary and the
// chunk indexes; a file without a footer (kill -9, power cut) is scanned record by record and every
// message of every complete chunk is recovered, with what was lost reported. Every length is
// checked against the bytes that hold it before anything is allocated, every CRC is checked, and
// messages always come in log-time order. verify() streams a whole file and checks everything.

#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "vantage/core/error.hpp"
#include "vantage/mcap/records.hpp"

namespace vantage::mcap {

struct ReaderOptions {
  bool allow_recovery = true;  ///< scan a file without footer instead of failing
  /// Refuse a chunk that declares more uncompressed bytes (a bad length must not allocate GBs).
  std::uint64_t max_chunk_uncompressed_bytes = std::uint64_t{1} << 30;
  /// Refuse a record longer than this (attachments included).
  std::uint64_t max_record_bytes = std::uint64_t{4} << 30;
};

/// How the file was opened and, for a truncated file, what was lost.
struct OpenInfo {
  std::uint64_t file_size = 0;
  bool indexed = false;    ///< the summary and its chunk indexes were used
  bool truncated = false;  ///< no footer: the file was scanned and its tail is incomplete
  std::uint64_t valid_end = 0;   ///< end offset of the last complete record (file_size if not truncated)
  std::uint64_t lost_bytes = 0;  ///< file_size - valid_end
  /// The incomplete record at valid_end, if any: its opcode and what its header says.
  std::optional<std::uint8_t> lost_record_opcode;
  std::optional<std::uint64_t> lost_chunk_start_ns;  ///< time range of an incomplete chunk's messages
  std::optional<std::uint64_t> lost_chunk_end_ns;
  std::string reason;  ///< why the scan stopped, with the offset ("" when not truncated)
};

struct ReadOptions {
  std::set<std::uint16_t> channels;  ///< empty = all
  std::uint64_t start_ns = 0;        ///< log_time >= start_ns
  std::uint64_t end_ns = UINT64_MAX; ///< log_time <= end_ns
};

/// Return false to stop reading.
using MessageCallback = std::function<bool(const MessageView&)>;

class Reader {
 public:
  /// Reads magic, Header, Footer and summary; without a footer (and allow_recovery) scans the
  /// file. Errors name the byte offset and the reason (bad magic, bad CRC, bad length, ...).
  static Expected<Reader> open(const std::filesystem::path& path, ReaderOptions options = {});

  Reader(Reader&&) noexcept;
  Reader& operator=(Reader&&) noexcept;
  ~Reader();

  const OpenInfo& info() const;
  const Header& header() const;
  const std::map<std::uint16_t, Schema>& schemas() const;
  const std::map<std::uint16_t, Channel>& channels() const;
  /// The summary's Statistics; for a scanned file, counted over the complete chunks.
  const Statistics& statistics() const;
  bool has_statistics_record() const;  ///< false when statistics() was computed by the scan
  const std::vector<ChunkIndex>& chunk_indexes() const;  ///< in file order
  const std::vector<AttachmentIndex>& attachment_indexes() const;
  const std::vector<MetadataIndex>& metadata_indexes() const;

  /// Reads one record (its CRC checked).
  Expected<Attachment> read_attachment(const AttachmentIndex& index) const;
  Expected<Metadata> read_metadata(const MetadataIndex& index) const;
  /// Every Metadata record, in file order.
  Expected<std::vector<Metadata>> read_all_metadata() const;

  /// Messages in log-time order (ties: file order), chunk by chunk (each chunk's CRC checked) so
  /// memory stays near the size of the chunks whose times overlap. Returns how many were passed to
  /// the callback. A bad chunk ends the read with an error naming its offset; messages already
  /// delivered were all before it in log time.
  Expected<std::uint64_t> read_messages(const MessageCallback& callback, const ReadOptions& options = {}) const;

 private:
  struct Impl;
  explicit Reader(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

/// What verify() found in a file that passed.
struct VerifyReport {
  std::uint64_t file_size = 0;
  std::map<std::uint8_t, std::uint64_t> records_by_opcode;  ///< top level and inside chunks
  std::uint64_t messages = 0;
  std::uint64_t chunks = 0;
  std::map<std::uint16_t, std::uint64_t> messages_by_channel;
  bool has_summary = false;
  bool truncated = false;          ///< only with allow_truncated: the file ends without a footer
  std::uint64_t valid_end = 0;     ///< end of the last complete record
  std::string truncation_reason;
};

struct VerifyOptions {
  bool allow_truncated = false;  ///< report a missing footer instead of failing on it
  std::uint64_t max_chunk_uncompressed_bytes = std::uint64_t{1} << 30;
  /// Called for every message in file order (inside each chunk: record order).
  MessageCallback on_message;
};

/// Streams the whole file: magic, Header first, every record's length, every chunk's CRC and
/// decompressed size, the records inside chunks, message indexes against their chunk, the data
/// section CRC, attachment CRCs, the summary (its CRC, chunk indexes against the chunks, statistics
/// against the counts, summary offsets against the groups) and the footer. The first problem is an
/// error naming its byte offset (inside a chunk: the chunk's offset and the offset in its records).
Expected<VerifyReport> verify(const std::filesystem::path& path, const VerifyOptions& options = {});

}  // namespace vantage::mcap
