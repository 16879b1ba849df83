#include "vantage/mcap/writer.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <optional>
#include <tuple>
#include <vector>

#include "format.hpp"

namespace vantage::mcap {

using detail::Bytes;

struct Writer::Impl {
  std::filesystem::path path;
  WriterOptions options;
  int fd = -1;
  bool closed = false;
  bool data_ended = false;           // DataEnd written: later bytes are not in the data section CRC
  std::optional<Error> error;        // the first I/O failure; every later call returns it
  std::uint64_t offset = 0;          // bytes in the file
  std::uint32_t data_crc = 0;

  std::vector<Schema> schemas;       // id = index + 1
  std::vector<Channel> channels;     // id = index
  std::vector<bool> channel_valid;   // false: its schema id was unknown, nothing was written
  Statistics stats;
  std::vector<ChunkIndex> chunk_indexes;
  std::vector<AttachmentIndex> attachment_indexes;
  std::vector<MetadataIndex> metadata_indexes;

  // The open chunk: uncompressed records, its time range and one message index per channel.
  Bytes chunk;
  std::uint64_t chunk_messages = 0;
  std::uint64_t chunk_start_ns = 0;
  std::uint64_t chunk_end_ns = 0;
  std::vector<detail::MessageIndexRecord> chunk_message_indexes;  // in order of first message
  std::map<std::uint16_t, std::size_t> chunk_index_slot;

  Bytes compressed;
  Bytes record;

  ~Impl() {
    if (fd >= 0) ::close(fd);
  }

  Expected<void> write_bytes(std::span<const std::byte> bytes) {
    if (error) return std::unexpected(*error);
    const std::byte* p = bytes.data();
    std::size_t left = bytes.size();
    while (left > 0) {
      const ssize_t n = ::write(fd, p, left);
      if (n < 0) {
        if (errno == EINTR) continue;
        error = Error{ErrorCode::kIoError, fmt::format("{}: writing {} bytes at offset {} failed: {}", path.string(),
                                                       left, offset, std::strerror(errno))};
        return std::unexpected(*error);
      }
      if (!data_ended) data_crc = detail::crc32(data_crc, std::span(p, static_cast<std::size_t>(n)));
      p += n;
      left -= static_cast<std::size_t>(n);
      offset += static_cast<std::uint64_t>(n);
    }
    return {};
  }

  Expected<void> usable() const {
    if (closed) return fail(ErrorCode::kInvalidArgument, fmt::format("{}: the writer is closed", path.string()));
    if (error) return std::unexpected(*error);
    return {};
  }

  Expected<void> write_chunk() {
    if (chunk_messages == 0) return {};
    if (auto r = detail::compress(options.compression, options.zstd_level, chunk, compressed); !r) {
      error = Error{r.error().code, fmt::format("{}: {}", path.string(), r.error().message)};
      return std::unexpected(*error);
    }
    const std::string_view compression = compression_name(options.compression);
    ChunkIndex index;
    index.message_start_time_ns = chunk_start_ns;
    index.message_end_time_ns = chunk_end_ns;
    index.chunk_start_offset = offset;
    index.compression = std::string(compression);
    index.compressed_size = compressed.size();
    index.uncompressed_size = chunk.size();

    // Chunk and message indexes in one write: a kill -9 leaves the chunk whole or absent far more
    // often than cut (a cut one is detected by its length and CRC anyway).
    record.clear();
    const std::size_t start = detail::begin_record(record, static_cast<std::uint8_t>(Opcode::kChunk));
    detail::put<std::uint64_t>(record, chunk_start_ns);
    detail::put<std::uint64_t>(record, chunk_end_ns);
    detail::put<std::uint64_t>(record, chunk.size());
    detail::put<std::uint32_t>(record, detail::crc32(0, chunk));
    detail::put_string(record, compression);
    detail::put<std::uint64_t>(record, compressed.size());
    detail::put_raw(record, compressed.data(), compressed.size());
    index.chunk_length = detail::end_record(record, start);
    for (const auto& mi : chunk_message_indexes) {
      index.message_index_offsets[mi.channel_id] = offset + record.size();
      const std::size_t s = detail::begin_record(record, static_cast<std::uint8_t>(Opcode::kMessageIndex));
      detail::put<std::uint16_t>(record, mi.channel_id);
      detail::put<std::uint32_t>(record, static_cast<std::uint32_t>(mi.entries.size() * 16));
      for (const auto& [t, o] : mi.entries) {
        detail::put<std::uint64_t>(record, t);
        detail::put<std::uint64_t>(record, o);
      }
      index.message_index_length += detail::end_record(record, s);
    }
    if (auto r = write_bytes(record); !r) return r;
    chunk_indexes.push_back(std::move(index));
    ++stats.chunk_count;
    chunk.clear();
    chunk_messages = 0;
    chunk_message_indexes.clear();
    chunk_index_slot.clear();
    return {};
  }

  /// Writes one record (outside chunks) built by `fill`; returns its offset and whole length.
  template <typename Fill>
  Expected<std::pair<std::uint64_t, std::uint64_t>> write_record(Opcode opcode, Fill&& fill) {
    record.clear();
    const std::size_t start = detail::begin_record(record, static_cast<std::uint8_t>(opcode));
    fill(record, start);
    const std::uint64_t length = detail::end_record(record, start);
    const std::uint64_t at = offset;
    if (auto r = write_bytes(record); !r) return std::unexpected(r.error());
    return std::pair{at, length};
  }
};

Writer::Writer(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Writer::Writer(Writer&&) noexcept = default;
Writer& Writer::operator=(Writer&& other) noexcept {
  if (this != &other) {
    if (impl_ && !impl_->closed) (void)close();
    impl_ = std::move(other.impl_);
  }
  return *this;
}
Writer::~Writer() {
  if (impl_ && !impl_->closed) (void)close();
}

Expected<Writer> Writer::open(const std::filesystem::path& path, WriterOptions options) {
  if (options.chunk_size_bytes == 0) {
    return fail(ErrorCode::kInvalidArgument, fmt::format("{}: chunk_size_bytes must be > 0", path.string()));
  }
  auto impl = std::make_unique<Impl>();
  impl->path = path;
  impl->options = std::move(options);
  impl->fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (impl->fd < 0) {
    return fail(ErrorCode::kIoError, fmt::format("{}: cannot create: {}", path.string(), std::strerror(errno)));
  }
  Bytes start;
  for (std::uint8_t b : kMagic) start.push_back(std::byte{b});
  const std::size_t h = detail::begin_record(start, static_cast<std::uint8_t>(Opcode::kHeader));
  detail::put_header(start, Header{impl->options.profile, impl->options.library});
  detail::end_record(start, h);
  if (auto r = impl->write_bytes(start); !r) return std::unexpected(r.error());
  impl->chunk.reserve(impl->options.chunk_size_bytes + (impl->options.chunk_size_bytes >> 3));
  return Writer(std::move(impl));
}

std::uint16_t Writer::add_schema(std::string_view name, std::string_view encoding, std::span<const std::byte> data) {
  Impl& w = *impl_;
  for (const Schema& s : w.schemas) {
    if (s.name == name && s.encoding == encoding && std::ranges::equal(s.data, data)) return s.id;
  }
  if (w.schemas.size() >= 0xFFFF) {
    if (!w.error) w.error = Error{ErrorCode::kInvalidArgument, fmt::format("{}: more than 65535 schemas", w.path.string())};
    return 0;
  }
  Schema s;
  s.id = static_cast<std::uint16_t>(w.schemas.size() + 1);
  s.name = std::string(name);
  s.encoding = std::string(encoding);
  s.data.assign(data.begin(), data.end());
  if (w.usable()) {
    (void)w.write_record(Opcode::kSchema, [&](Bytes& out, std::size_t) { detail::put_schema(out, s); });
  }
  w.schemas.push_back(std::move(s));
  ++w.stats.schema_count;
  return w.schemas.back().id;
}

std::uint16_t Writer::add_channel(std::uint16_t schema_id, std::string_view topic, std::string_view message_encoding,
                                  const std::map<std::string, std::string>& metadata) {
  Impl& w = *impl_;
  for (std::size_t i = 0; i < w.channels.size(); ++i) {
    const Channel& c = w.channels[i];
    if (w.channel_valid[i] && c.schema_id == schema_id && c.topic == topic && c.message_encoding == message_encoding &&
        c.metadata == metadata) {
      return c.id;
    }
  }
  if (w.channels.size() > 0xFFFF) {
    if (!w.error) w.error = Error{ErrorCode::kInvalidArgument, fmt::format("{}: more than 65536 channels", w.path.string())};
    return 0xFFFF;
  }
  Channel c;
  c.id = static_cast<std::uint16_t>(w.channels.size());
  c.schema_id = schema_id;
  c.topic = std::string(topic);
  c.message_encoding = std::string(message_encoding);
  c.metadata = metadata;
  const bool valid = schema_id == 0 || schema_id <= w.schemas.size();
  if (valid) {
    if (w.usable()) {
      (void)w.write_record(Opcode::kChannel, [&](Bytes& out, std::size_t) { detail::put_channel(out, c); });
    }
    ++w.stats.channel_count;
  }
  w.channels.push_back(std::move(c));
  w.channel_valid.push_back(valid);
  return w.channels.back().id;
}

Expected<void> Writer::write(std::uint16_t channel_id, std::uint32_t sequence, std::uint64_t log_time_ns,
                             std::uint64_t publish_time_ns, std::span<const std::byte> payload) {
  Impl& w = *impl_;
  if (auto r = w.usable(); !r) return r;
  if (channel_id >= w.channels.size()) {
    return fail(ErrorCode::kInvalidArgument, fmt::format("{}: write on channel {}, which add_channel() did not return",
                                                         w.path.string(), channel_id));
  }
  if (!w.channel_valid[channel_id]) {
    return fail(ErrorCode::kInvalidArgument,
                fmt::format("{}: channel {} ('{}') names schema {}, which add_schema() did not return", w.path.string(),
                            channel_id, w.channels[channel_id].topic, w.channels[channel_id].schema_id));
  }
  const std::uint64_t at = w.chunk.size();
  const std::size_t start = detail::begin_record(w.chunk, static_cast<std::uint8_t>(Opcode::kMessage));
  detail::put<std::uint16_t>(w.chunk, channel_id);
  detail::put<std::uint32_t>(w.chunk, sequence);
  detail::put<std::uint64_t>(w.chunk, log_time_ns);
  detail::put<std::uint64_t>(w.chunk, publish_time_ns);
  detail::put_raw(w.chunk, payload.data(), payload.size());
  detail::end_record(w.chunk, start);

  auto [slot, added] = w.chunk_index_slot.try_emplace(channel_id, w.chunk_message_indexes.size());
  if (added) w.chunk_message_indexes.push_back({channel_id, {}});
  w.chunk_message_indexes[slot->second].entries.emplace_back(log_time_ns, at);
  if (w.chunk_messages == 0) {
    w.chunk_start_ns = w.chunk_end_ns = log_time_ns;
  } else {
    w.chunk_start_ns = std::min(w.chunk_start_ns, log_time_ns);
    w.chunk_end_ns = std::max(w.chunk_end_ns, log_time_ns);
  }
  ++w.chunk_messages;

  Statistics& s = w.stats;
  if (s.message_count == 0) {
    s.message_start_time_ns = s.message_end_time_ns = log_time_ns;
  } else {
    s.message_start_time_ns = std::min(s.message_start_time_ns, log_time_ns);
    s.message_end_time_ns = std::max(s.message_end_time_ns, log_time_ns);
  }
  ++s.message_count;
  ++s.channel_message_counts[channel_id];

  if (w.chunk.size() >= w.options.chunk_size_bytes) return w.write_chunk();
  return {};
}

Expected<void> Writer::write_metadata(std::string_view name, const std::map<std::string, std::string>& metadata) {
  Impl& w = *impl_;
  if (auto r = w.usable(); !r) return r;
  auto written = w.write_record(Opcode::kMetadata, [&](Bytes& out, std::size_t) {
    detail::put_string(out, name);
    detail::put_string_map(out, metadata);
  });
  if (!written) return std::unexpected(written.error());
  w.metadata_indexes.push_back({written->first, written->second, std::string(name)});
  ++w.stats.metadata_count;
  return {};
}

Expected<void> Writer::write_attachment(std::string_view name, std::string_view media_type, std::uint64_t log_time_ns,
                                        std::uint64_t create_time_ns, std::span<const std::byte> data) {
  Impl& w = *impl_;
  if (auto r = w.usable(); !r) return r;
  auto written = w.write_record(Opcode::kAttachment, [&](Bytes& out, std::size_t content) {
    detail::put<std::uint64_t>(out, log_time_ns);
    detail::put<std::uint64_t>(out, create_time_ns);
    detail::put_string(out, name);
    detail::put_string(out, media_type);
    detail::put<std::uint64_t>(out, data.size());
    detail::put_raw(out, data.data(), data.size());
    detail::put<std::uint32_t>(out, detail::crc32(0, std::span(out).subspan(content)));
  });
  if (!written) return std::unexpected(written.error());
  AttachmentIndex index;
  index.offset = written->first;
  index.length = written->second;
  index.log_time_ns = log_time_ns;
  index.create_time_ns = create_time_ns;
  index.data_size = data.size();
  index.name = std::string(name);
  index.media_type = std::string(media_type);
  w.attachment_indexes.push_back(std::move(index));
  ++w.stats.attachment_count;
  return {};
}

Expected<void> Writer::flush() {
  Impl& w = *impl_;
  if (auto r = w.usable(); !r) return r;
  if (auto r = w.write_chunk(); !r) return r;
  if (w.options.sync_on_flush && ::fdatasync(w.fd) != 0) {
    return fail(ErrorCode::kIoError, fmt::format("{}: fdatasync failed: {}", w.path.string(), std::strerror(errno)));
  }
  return {};
}

Expected<void> Writer::close() {
  if (!impl_ || impl_->closed) return {};
  Impl& w = *impl_;
  auto finish = [&]() -> Expected<void> {
    if (w.error) return std::unexpected(*w.error);
    if (auto r = w.write_chunk(); !r) return r;
    const std::uint32_t data_crc = w.data_crc;
    w.data_ended = true;
    if (auto r = w.write_record(Opcode::kDataEnd, [&](Bytes& out, std::size_t) { detail::put<std::uint32_t>(out, data_crc); });
        !r) {
      return std::unexpected(r.error());
    }

    // Summary, grouped by opcode, then one SummaryOffset per group, then the footer: built in one
    // buffer so the summary CRC covers exactly what is written.
    const std::uint64_t summary_start = w.offset;
    Bytes out;
    std::vector<detail::SummaryOffset> groups;
    auto group = [&](Opcode opcode, auto&& each) {
      const std::size_t begin = out.size();
      each();
      if (out.size() > begin) {
        groups.push_back({static_cast<std::uint8_t>(opcode), summary_start + begin, out.size() - begin});
      }
    };
    auto put_record = [&](Opcode opcode, auto&& fill) {
      const std::size_t s = detail::begin_record(out, static_cast<std::uint8_t>(opcode));
      fill();
      detail::end_record(out, s);
    };
    group(Opcode::kSchema, [&] {
      for (const Schema& s : w.schemas) put_record(Opcode::kSchema, [&] { detail::put_schema(out, s); });
    });
    group(Opcode::kChannel, [&] {
      for (std::size_t i = 0; i < w.channels.size(); ++i) {
        if (w.channel_valid[i]) put_record(Opcode::kChannel, [&] { detail::put_channel(out, w.channels[i]); });
      }
    });
    group(Opcode::kStatistics, [&] { put_record(Opcode::kStatistics, [&] { detail::put_statistics(out, w.stats); }); });
    group(Opcode::kMetadataIndex, [&] {
      for (const auto& m : w.metadata_indexes) put_record(Opcode::kMetadataIndex, [&] { detail::put_metadata_index(out, m); });
    });
    group(Opcode::kAttachmentIndex, [&] {
      for (const auto& a : w.attachment_indexes) {
        put_record(Opcode::kAttachmentIndex, [&] { detail::put_attachment_index(out, a); });
      }
    });
    group(Opcode::kChunkIndex, [&] {
      for (const auto& c : w.chunk_indexes) put_record(Opcode::kChunkIndex, [&] { detail::put_chunk_index(out, c); });
    });
    const std::uint64_t summary_offset_start = summary_start + out.size();
    for (const auto& g : groups) {
      put_record(Opcode::kSummaryOffset, [&] {
        detail::put<std::uint8_t>(out, g.group_opcode);
        detail::put<std::uint64_t>(out, g.group_start);
        detail::put<std::uint64_t>(out, g.group_length);
      });
    }
    // The footer's CRC covers the summary, the summary offsets and the footer up to its CRC field.
    out.push_back(static_cast<std::byte>(Opcode::kFooter));
    detail::put<std::uint64_t>(out, detail::kFooterContent);
    detail::put<std::uint64_t>(out, summary_start);
    detail::put<std::uint64_t>(out, summary_offset_start);
    detail::put<std::uint32_t>(out, detail::crc32(0, out));
    for (std::uint8_t b : kMagic) out.push_back(std::byte{b});
    if (auto r = w.write_bytes(out); !r) return r;
    if (::fsync(w.fd) != 0) {
      return fail(ErrorCode::kIoError, fmt::format("{}: fsync failed: {}", w.path.string(), std::strerror(errno)));
    }
    return {};
  };
  auto result = finish();
  w.closed = true;
  if (::close(w.fd) != 0 && result) {
    result = fail(ErrorCode::kIoError, fmt::format("{}: close failed: {}", w.path.string(), std::strerror(errno)));
  }
  w.fd = -1;
  return result;
}

bool Writer::is_open() const { return impl_ && !impl_->closed; }
const std::filesystem::path& Writer::path() const { return impl_->path; }
const Statistics& Writer::statistics() const { return impl_->stats; }
std::uint64_t Writer::message_count(std::uint16_t channel_id) const {
  auto it = impl_->stats.channel_message_counts.find(channel_id);
  return it == impl_->stats.channel_message_counts.end() ? 0 : it->second;
}
std::uint64_t Writer::bytes_written() const { return impl_->offset; }
std::uint64_t Writer::pending_messages() const { return impl_->chunk_messages; }

}  // namespace vantage::mcap
