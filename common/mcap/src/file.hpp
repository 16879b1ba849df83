#pragma once
// Reading an MCAP file by offset (pread), and the steps the reader and verify() share: a record's
// prefix, a chunk's records decompressed and checked, and the records inside a chunk.

#include <cstdint>
#include <cstring>
#include <filesystem>
#include <functional>
#include <span>
#include <string>

#include "format.hpp"

namespace vantage::mcap::detail {

class File {
 public:
  static Expected<File> open(const std::filesystem::path& path);
  File(File&& other) noexcept;
  File& operator=(File&& other) noexcept;
  File(const File&) = delete;
  File& operator=(const File&) = delete;
  ~File();

  std::uint64_t size() const { return size_; }
  const std::filesystem::path& path() const { return path_; }
  /// Exactly `n` bytes at `offset` into `out` (resized); an error when the file is shorter.
  Expected<void> read(std::uint64_t offset, std::uint64_t n, Bytes& out) const;

 private:
  File() = default;
  std::filesystem::path path_;
  int fd_ = -1;
  std::uint64_t size_ = 0;
};

struct RecordPrefix {
  std::uint64_t offset = 0;  ///< of the opcode
  std::uint8_t opcode = 0;
  std::uint64_t length = 0;  ///< of the content
  std::uint64_t end() const { return offset + kRecordPrefix + length; }
};

/// The prefix of the record at `offset`; the caller checks that `length` fits the file.
Expected<RecordPrefix> read_prefix(const File& file, std::uint64_t offset);

struct LoadedChunk {
  ChunkHeader header;
  Bytes records;  ///< decompressed, CRC checked
};

/// The Chunk record at `offset` (its whole record must lie below `limit`): read, decompressed and
/// checked. `scratch` holds the compressed bytes.
Expected<void> load_chunk(const File& file, std::uint64_t offset, std::uint64_t limit, std::uint64_t max_uncompressed,
                          Bytes& scratch, LoadedChunk& out);

/// Calls `each(opcode, content, offset in the records)` for every record in a chunk's
/// decompressed records, checking each length against what is left. Errors name the chunk's
/// file offset and the offset inside its records.
Expected<void> for_each_chunk_record(
    std::span<const std::byte> records, std::uint64_t chunk_offset,
    const std::function<Expected<void>(std::uint8_t, std::span<const std::byte>, std::uint64_t)>& each);

/// A malformed file: what the reader and verify() return, the offset and reason in the message.
inline std::unexpected<Error> bad(std::string message) { return fail(ErrorCode::kInvalidArgument, std::move(message)); }

inline bool is_magic(std::span<const std::byte> b) { return b.size() == 8 && std::memcmp(b.data(), kMagic, 8) == 0; }

/// "path: message" for an error from this library's parsers.
Error in_file(const std::filesystem::path& path, const Error& error);

}  // namespace vantage::mcap::detail
