#include "file.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace vantage::mcap::detail {

Expected<File> File::open(const std::filesystem::path& path) {
  File f;
  f.path_ = path;
  f.fd_ = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (f.fd_ < 0) {
    return fail(errno == ENOENT ? ErrorCode::kNotFound : ErrorCode::kIoError,
                fmt::format("{}: cannot open: {}", path.string(), std::strerror(errno)));
  }
  struct stat st{};
  if (::fstat(f.fd_, &st) != 0) {
    return fail(ErrorCode::kIoError, fmt::format("{}: cannot stat: {}", path.string(), std::strerror(errno)));
  }
  if (!S_ISREG(st.st_mode)) return fail(ErrorCode::kInvalidArgument, fmt::format("{}: not a regular file", path.string()));
  f.size_ = static_cast<std::uint64_t>(st.st_size);
  return f;
}

File::File(File&& other) noexcept : path_(std::move(other.path_)), fd_(other.fd_), size_(other.size_) { other.fd_ = -1; }
File& File::operator=(File&& other) noexcept {
  if (this != &other) {
    if (fd_ >= 0) ::close(fd_);
    path_ = std::move(other.path_);
    fd_ = other.fd_;
    size_ = other.size_;
    other.fd_ = -1;
  }
  return *this;
}
File::~File() {
  if (fd_ >= 0) ::close(fd_);
}

Expected<void> File::read(std::uint64_t offset, std::uint64_t n, Bytes& out) const {
  if (offset > size_ || n > size_ - offset) {
    return fail(ErrorCode::kInvalidArgument, fmt::format("offset {}: {} bytes asked for, the file ends at {}", offset,
                                                         n, size_));
  }
  out.resize(static_cast<std::size_t>(n));
  std::size_t done = 0;
  while (done < n) {
    const ssize_t r = ::pread(fd_, out.data() + done, n - done, static_cast<off_t>(offset + done));
    if (r < 0) {
      if (errno == EINTR) continue;
      return fail(ErrorCode::kIoError, fmt::format("offset {}: read failed: {}", offset + done, std::strerror(errno)));
    }
    if (r == 0) {
      return fail(ErrorCode::kIoError, fmt::format("offset {}: the file ended early (shrunk while reading?)", offset + done));
    }
    done += static_cast<std::size_t>(r);
  }
  return {};
}

Expected<RecordPrefix> read_prefix(const File& file, std::uint64_t offset) {
  Bytes b;
  if (auto r = file.read(offset, kRecordPrefix, b); !r) return std::unexpected(r.error());
  RecordPrefix p;
  p.offset = offset;
  p.opcode = static_cast<std::uint8_t>(b[0]);
  std::memcpy(&p.length, b.data() + 1, 8);
  return p;
}

Expected<void> load_chunk(const File& file, std::uint64_t offset, std::uint64_t limit, std::uint64_t max_uncompressed,
                          Bytes& scratch, LoadedChunk& out) {
  auto prefix = read_prefix(file, offset);
  if (!prefix) return std::unexpected(prefix.error());
  if (prefix->opcode != static_cast<std::uint8_t>(Opcode::kChunk)) {
    return fail(ErrorCode::kInvalidArgument, fmt::format("offset {}: expected a Chunk record, found opcode {:#04x} ({})",
                                                         offset, prefix->opcode, opcode_name(prefix->opcode)));
  }
  if (prefix->length > limit - std::min(limit, offset + kRecordPrefix)) {
    return fail(ErrorCode::kInvalidArgument, fmt::format("offset {}: Chunk record length {} runs past offset {}", offset,
                                                         prefix->length, limit));
  }
  if (auto r = file.read(offset + kRecordPrefix, prefix->length, scratch); !r) return std::unexpected(r.error());
  auto header = parse_chunk_header(scratch, offset + kRecordPrefix);
  if (!header) return std::unexpected(header.error());
  out.header = std::move(*header);
  const std::size_t records_at = static_cast<std::size_t>(out.header.records_offset - offset - kRecordPrefix);
  auto records = std::span<const std::byte>(scratch).subspan(records_at, out.header.records_size);
  return decompress_chunk(out.header, records, offset, max_uncompressed, out.records);
}

Expected<void> for_each_chunk_record(
    std::span<const std::byte> records, std::uint64_t chunk_offset,
    const std::function<Expected<void>(std::uint8_t, std::span<const std::byte>, std::uint64_t)>& each) {
  std::uint64_t pos = 0;
  while (pos < records.size()) {
    const std::uint64_t left = records.size() - pos;
    if (left < kRecordPrefix) {
      return fail(ErrorCode::kInvalidArgument,
                  fmt::format("chunk at offset {}: {} stray bytes at record offset {} (a record needs 9)", chunk_offset,
                              left, pos));
    }
    const auto opcode = static_cast<std::uint8_t>(records[pos]);
    std::uint64_t length = 0;
    std::memcpy(&length, records.data() + pos + 1, 8);
    if (length > left - kRecordPrefix) {
      return fail(ErrorCode::kInvalidArgument,
                  fmt::format("chunk at offset {}: {} record at record offset {} declares {} bytes, {} are left",
                              chunk_offset, opcode_name(opcode), pos, length, left - kRecordPrefix));
    }
    if (auto r = each(opcode, records.subspan(pos + kRecordPrefix, length), pos); !r) {
      return fail(r.error().code, fmt::format("chunk at offset {}, record offset {}: {}", chunk_offset, pos,
                                              r.error().message));
    }
    pos += kRecordPrefix + length;
  }
  return {};
}

Error in_file(const std::filesystem::path& path, const Error& error) {
  return Error{error.code, fmt::format("{}: {}", path.string(), error.message)};
}

}  // namespace vantage::mcap::detail
