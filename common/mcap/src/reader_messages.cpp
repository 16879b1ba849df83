// Messages in log-time order: the chunks and loose messages that may hold wanted messages, loaded
// lazily and merged through a heap, so that only the sources overlapping the next message are held.
#include <algorithm>
#include <queue>

#include "reader_impl.hpp"

namespace vantage::mcap {

using detail::bad;
using detail::Bytes;
using detail::kRecordPrefix;
using detail::Source;

namespace {

/// A message found in a loaded source, waiting for its turn.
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

/// Log time, then file order: ties come out as they lie in the file.
struct Later {
  bool operator()(const Pending& a, const Pending& b) const {
    if (a.log_time_ns != b.log_time_ns) return a.log_time_ns > b.log_time_ns;
    if (a.source_offset != b.source_offset) return a.source_offset > b.source_offset;
    return a.record_offset > b.record_offset;
  }
};

/// A loaded source's bytes, kept while messages in the heap point into them.
struct Buffer {
  Bytes bytes;
  std::uint64_t left = 0;
};

/// The sources that may hold a wanted message, by start time then offset.
std::vector<Source> wanted_sources(const std::vector<ChunkIndex>& chunk_indexes, const std::vector<Source>& loose,
                                   const ReadOptions& options) {
  std::vector<Source> sources;
  for (const ChunkIndex& c : chunk_indexes) {
    if (c.message_end_time_ns < options.start_ns || c.message_start_time_ns > options.end_ns) continue;
    // An indexed chunk lists its channels; skip it when none is wanted.
    if (!options.channels.empty() && !c.message_index_offsets.empty() &&
        std::none_of(c.message_index_offsets.begin(), c.message_index_offsets.end(),
                     [&](const auto& kv) { return options.channels.contains(kv.first); })) {
      continue;
    }
    sources.push_back({c.message_start_time_ns, c.message_end_time_ns, c.chunk_start_offset, c.chunk_length, true, &c});
  }
  for (const Source& s : loose) {
    if (s.start_ns >= options.start_ns && s.start_ns <= options.end_ns) sources.push_back(s);
  }
  std::stable_sort(sources.begin(), sources.end(), [](const Source& a, const Source& b) {
    return a.start_ns != b.start_ns ? a.start_ns < b.start_ns : a.offset < b.offset;
  });
  return sources;
}

class MessageMerge {
 public:
  MessageMerge(const detail::File& file, const std::map<std::uint16_t, Channel>& channels, std::uint64_t data_limit,
               std::uint64_t max_chunk_uncompressed_bytes, const ReadOptions& options)
      : file_(file),
        channels_(channels),
        data_limit_(data_limit),
        max_chunk_uncompressed_bytes_(max_chunk_uncompressed_bytes),
        options_(options) {}

  Expected<std::uint64_t> run(const std::vector<Source>& sources, const MessageCallback& callback) {
    std::uint64_t delivered = 0;
    std::size_t next = 0;
    while (true) {
      // Every source that may hold a message at or before the earliest pending one is loaded first:
      // no unloaded source starts earlier, so the heap's top is the next message in log time.
      while (next < sources.size() && (heap_.empty() || sources[next].start_ns <= heap_.top().log_time_ns)) {
        if (auto e = load(sources[next]); !e) return std::unexpected(e.error());
        ++next;
      }
      if (heap_.empty()) break;
      const Pending p = heap_.top();
      heap_.pop();
      Buffer& buf = buffers_.at(p.buffer);
      MessageView view;
      view.channel_id = p.channel_id;
      view.sequence = p.sequence;
      view.log_time_ns = p.log_time_ns;
      view.publish_time_ns = p.publish_time_ns;
      view.data = std::span<const std::byte>(buf.bytes).subspan(p.data_at, p.data_size);
      view.chunk_offset = p.chunk_offset;
      ++delivered;
      const bool go_on = callback(view);
      if (--buf.left == 0) buffers_.erase(p.buffer);
      if (!go_on) break;
    }
    return delivered;
  }

 private:
  bool wanted(std::uint16_t channel) const {
    return options_.channels.empty() || options_.channels.contains(channel);
  }

  Expected<void> load(const Source& s) {
    const std::size_t id = next_buffer_++;
    Buffer& buf = buffers_[id];
    if (auto e = s.chunk ? load_chunk(s, id, buf) : load_loose(s, id, buf); !e) return e;
    if (buf.left == 0) buffers_.erase(id);
    return {};
  }

  Expected<void> load_chunk(const Source& s, std::size_t id, Buffer& buf) {
    detail::LoadedChunk chunk;
    if (auto e = detail::load_chunk(file_, s.offset, data_limit_, max_chunk_uncompressed_bytes_, scratch_, chunk); !e) {
      return e;
    }
    if (s.index && (chunk.header.message_start_time_ns != s.index->message_start_time_ns ||
                    chunk.header.message_end_time_ns != s.index->message_end_time_ns)) {
      return bad(fmt::format("offset {}: the Chunk's time range {}..{} differs from its ChunkIndex's {}..{}", s.offset,
                             chunk.header.message_start_time_ns, chunk.header.message_end_time_ns,
                             s.index->message_start_time_ns, s.index->message_end_time_ns));
    }
    buf.bytes = std::move(chunk.records);
    return detail::for_each_chunk_record(
        buf.bytes, s.offset, [&](std::uint8_t op, std::span<const std::byte> c, std::uint64_t at) -> Expected<void> {
          if (op != static_cast<std::uint8_t>(Opcode::kMessage)) return {};
          return push(s, id, buf, c, at, at + kRecordPrefix);
        });
  }

  Expected<void> load_loose(const Source& s, std::size_t id, Buffer& buf) {
    if (auto e = file_.read(s.offset, s.length, buf.bytes); !e) return e;
    return push(s, id, buf, std::span<const std::byte>(buf.bytes).subspan(kRecordPrefix), 0, s.offset + kRecordPrefix);
  }

  Expected<void> push(const Source& s, std::size_t id, Buffer& buf, std::span<const std::byte> content,
                      std::uint64_t record_at, std::uint64_t content_at) {
    auto m = detail::parse_message(content, content_at);
    if (!m) return std::unexpected(m.error());
    if (!channels_.contains(m->channel_id)) {
      return bad(fmt::format("Message on channel {}, which the file's Channel records do not define", m->channel_id));
    }
    // A message outside its chunk's declared range would come out of order: refuse the chunk.
    if (m->log_time_ns < s.start_ns || m->log_time_ns > s.end_ns) {
      return bad(fmt::format("Message log time {} outside the chunk's range {}..{}", m->log_time_ns, s.start_ns,
                             s.end_ns));
    }
    if (!wanted(m->channel_id) || m->log_time_ns < options_.start_ns || m->log_time_ns > options_.end_ns) return {};
    const auto data_at = static_cast<std::size_t>(m->data.data() - buf.bytes.data());
    heap_.push({m->log_time_ns, s.offset, record_at, s.chunk ? s.offset : 0, id, m->channel_id, m->sequence,
                m->publish_time_ns, data_at, m->data.size()});
    ++buf.left;
    return {};
  }

  const detail::File& file_;
  const std::map<std::uint16_t, Channel>& channels_;
  std::uint64_t data_limit_;
  std::uint64_t max_chunk_uncompressed_bytes_;
  const ReadOptions& options_;
  std::priority_queue<Pending, std::vector<Pending>, Later> heap_;
  std::map<std::size_t, Buffer> buffers_;
  std::size_t next_buffer_ = 0;
  Bytes scratch_;
};

}  // namespace

Expected<std::uint64_t> Reader::read_messages(const MessageCallback& callback, const ReadOptions& options) const {
  const Impl& r = *impl_;
  MessageMerge merge(r.file, r.channels, r.data_limit, r.options.max_chunk_uncompressed_bytes, options);
  auto delivered = merge.run(wanted_sources(r.chunk_indexes, r.loose, options), callback);
  if (!delivered) return r.error(delivered.error());
  return delivered;
}

}  // namespace vantage::mcap
