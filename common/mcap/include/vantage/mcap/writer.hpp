#pragma once
// An MCAP writer for recordings that may end by kill -9: messages go into chunks that are written
// (with their message indexes) as soon as they fill or on flush(), so a file cut anywhere keeps
// every message up to its last complete chunk. close() writes the summary that indexed readers use.

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <span>
#include <string>
#include <string_view>

#include "vantage/core/error.hpp"
#include "vantage/mcap/records.hpp"

namespace vantage::mcap {

struct WriterOptions {
  Compression compression = Compression::kZstd;  ///< of every chunk
  std::size_t chunk_size_bytes = 1 << 20;  ///< a chunk is written once its records reach this size
  std::string profile;                     ///< the Header's profile ("" = none)
  std::string library = "vantage";         ///< the Header's library
  int zstd_level = 1;                      ///< fast; recordings are written live
  bool sync_on_flush = false;              ///< fdatasync() on flush(): survives a power cut, not only kill -9
};

/// Not thread-safe: one thread writes. Move-only; the destructor closes an open file (errors lost:
/// call close() to see them).
class Writer {
 public:
  /// Creates (truncates) `path` and writes the magic and the Header.
  static Expected<Writer> open(const std::filesystem::path& path, WriterOptions options = {});

  Writer(Writer&&) noexcept;
  Writer& operator=(Writer&&) noexcept;
  ~Writer();

  /// Returns the schema's id (from 1). The same name, encoding and data give the same id. The
  /// Schema record is written at once (before any chunk holding messages that use it); an I/O
  /// error is returned by the next write(), flush() or close().
  std::uint16_t add_schema(std::string_view name, std::string_view encoding, std::span<const std::byte> data);
  /// Returns the channel's id (from 0). schema_id 0 = no schema; an unknown schema_id is reported
  /// by the next write(). Written at once, like schemas.
  std::uint16_t add_channel(std::uint16_t schema_id, std::string_view topic, std::string_view message_encoding,
                            const std::map<std::string, std::string>& metadata = {});

  /// Appends a message to the open chunk; writes the chunk when it reaches chunk_size_bytes.
  /// Fails on an unknown channel id, after close(), or when the file cannot be written.
  Expected<void> write(std::uint16_t channel_id, std::uint32_t sequence, std::uint64_t log_time_ns,
                       std::uint64_t publish_time_ns, std::span<const std::byte> payload);
  /// A Metadata record (e.g. the run id, scene, seed), written at once outside chunks.
  Expected<void> write_metadata(std::string_view name, const std::map<std::string, std::string>& metadata);
  /// An Attachment record (e.g. the scene file), written at once outside chunks, with its CRC.
  Expected<void> write_attachment(std::string_view name, std::string_view media_type, std::uint64_t log_time_ns,
                                  std::uint64_t create_time_ns, std::span<const std::byte> data);

  /// Closes the open chunk (if any message is in it) and writes it with its message indexes.
  Expected<void> flush();
  /// flush(), then DataEnd (data section CRC), the summary (schemas, channels, statistics, chunk,
  /// attachment and metadata indexes), summary offsets, Footer (summary CRC) and magic. Idempotent.
  Expected<void> close();

  bool is_open() const;
  const std::filesystem::path& path() const;
  /// Counts so far, as the summary's Statistics will give them (chunk_count: written chunks).
  const Statistics& statistics() const;
  std::uint64_t message_count(std::uint16_t channel_id) const;
  /// Bytes written to the file so far (the open chunk is not counted until it is written).
  std::uint64_t bytes_written() const;
  /// Messages appended but not yet in the file (in the open chunk).
  std::uint64_t pending_messages() const;

 private:
  struct Impl;
  explicit Writer(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace vantage::mcap
