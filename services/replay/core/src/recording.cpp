#include "vantage/replay/recording.hpp"

#include <fmt/format.h>

#include <algorithm>

#include "vantage/idl/schemas.hpp"

namespace vantage::replay {
namespace {

std::string_view line_at(std::string_view text, std::size_t& pos) {
  const std::size_t end = text.find('\n', pos);
  const std::string_view line = text.substr(pos, end == std::string_view::npos ? std::string_view::npos : end - pos);
  pos = end == std::string_view::npos ? text.size() + 1 : end + 1;
  return line;
}

std::string_view as_text(std::span<const std::byte> bytes) {
  return {reinterpret_cast<const char*>(bytes.data()), bytes.size()};
}

bool is_foxglove_schema(std::string_view name) {
  return name.starts_with("foxglove.") || name.starts_with("foxglove::");
}

std::string channel_name(const mcap::Channel& channel) {
  return fmt::format("channel {} ({})", channel.id, channel.topic);
}

}  // namespace

std::optional<LineDifference> first_difference(std::string_view recorded, std::string_view expected) {
  std::size_t a = 0, b = 0;
  for (std::size_t line = 1;; ++line) {
    const bool a_done = a > recorded.size(), b_done = b > expected.size();
    if (a_done && b_done) return std::nullopt;
    const std::string_view la = a_done ? std::string_view() : line_at(recorded, a);
    const std::string_view lb = b_done ? std::string_view() : line_at(expected, b);
    if (a_done != b_done || la != lb) return LineDifference{line, std::string(la), std::string(lb)};
  }
}

Expected<void> check_channel(const std::string& file, const mcap::Channel& channel, const mcap::Schema* schema,
                             const KnownTopic& known, std::string_view build_idl) {
  const auto refuse = [&](const std::string& why) {
    return fail(ErrorCode::kInvalidArgument, fmt::format("{}: {}: {}", file, channel_name(channel), why));
  };
  if (channel.message_encoding != "cdr") {
    return refuse(fmt::format("message encoding '{}', not cdr", channel.message_encoding));
  }
  if (schema == nullptr) return refuse(fmt::format("no schema (this build's type is {})", known.type_name));
  if (schema->name != known.type_name) {
    return refuse(fmt::format("schema '{}' is not this build's type of the topic, {}", schema->name, known.type_name));
  }
  if (schema->encoding != idl::kSchemaEncoding) {
    return refuse(fmt::format("schema {} has encoding '{}', not {}", schema->name, schema->encoding, idl::kSchemaEncoding));
  }
  if (build_idl.empty()) return refuse(fmt::format("this build has no IDL for {}", known.type_name));
  if (const auto diff = first_difference(as_text(schema->data), build_idl)) {
    return refuse(fmt::format("schema {} differs from this build's IDL at line {}: recorded '{}', this build '{}' (a "
                              "recording of another version of the messages: replay it with that version)",
                              schema->name, diff->line, diff->recorded, diff->expected));
  }
  return {};
}

namespace {

/// What one channel holds: its messages and their first and last log times.
struct Seen {
  std::uint64_t count = 0, first = UINT64_MAX, last = 0;
};

/// One pass over the whole file before anything is played: a flipped byte or a bad CRC anywhere
/// refuses the file here, not halfway through a replay. What each channel holds.
Expected<std::map<std::uint16_t, Seen>> verified_channels(const std::filesystem::path& file) {
  std::map<std::uint16_t, Seen> seen;
  mcap::VerifyOptions verify_options;
  verify_options.allow_truncated = true;
  verify_options.on_message = [&](const mcap::MessageView& m) {
    auto& s = seen[m.channel_id];
    ++s.count;
    s.first = std::min(s.first, m.log_time_ns);
    s.last = std::max(s.last, m.log_time_ns);
    return true;
  };
  auto report = mcap::verify(file, verify_options);
  if (!report) return std::unexpected(report.error());
  return seen;
}

/// Every topic asked for has a channel, or (`missing_topics_ok`) is listed as skipped.
Expected<void> check_wanted(const mcap::Reader& reader, const std::string& name, const std::set<std::string>& wanted,
                            const std::set<std::string>& found, bool missing_topics_ok,
                            std::vector<std::string>& skipped) {
  for (const auto& t : wanted) {
    if (!found.contains(t) && missing_topics_ok) {
      skipped.push_back(fmt::format("{}: no channel in the recording", t));
    } else if (!found.contains(t)) {
      std::string topics;
      for (const auto& [id, c] : reader.channels()) topics += fmt::format("{}{}", topics.empty() ? "" : ", ", c.topic);
      return fail(ErrorCode::kNotFound, fmt::format("{}: --topics: the recording has no channel '{}' (it has: {})", name, t, topics));
    }
  }
  return {};
}

}  // namespace

Expected<Recording> Recording::open(const std::filesystem::path& file, std::span<const KnownTopic> known,
                                    const OpenOptions& options) {
  Recording r;
  r.path_ = file;
  const std::string name = file.string();
  auto counted = verified_channels(file);
  if (!counted) return std::unexpected(counted.error());
  const std::map<std::uint16_t, Seen>& seen = *counted;
  auto reader = mcap::Reader::open(file);
  if (!reader) return std::unexpected(reader.error());
  r.reader_ = std::make_shared<mcap::Reader>(std::move(*reader));
  const auto& info = r.reader_->info();
  if (info.truncated) {
    r.truncation_ = Truncation{info.valid_end, info.lost_bytes, info.lost_chunk_start_ns, info.lost_chunk_end_ns,
                               info.reason};
  }

  std::set<std::string> wanted(options.topics.begin(), options.topics.end());
  std::set<std::string> found;
  for (const auto& [id, channel] : r.reader_->channels()) {
    const auto schema_it = r.reader_->schemas().find(channel.schema_id);
    const mcap::Schema* schema = schema_it == r.reader_->schemas().end() ? nullptr : &schema_it->second;
    const auto k = std::find_if(known.begin(), known.end(), [&](const KnownTopic& t) { return t.topic == channel.topic; });
    const auto s = seen.find(id);
    const std::uint64_t count = s == seen.end() ? 0 : s->second.count;
    if (!wanted.empty() && !wanted.contains(channel.topic)) {
      r.skipped_.push_back(fmt::format("{}: not selected", channel.topic));
      if (k != known.end() && schema != nullptr &&
          check_channel(name, channel, schema, *k, idl::schema_idl(k->type_name))) {
        r.unplayed_.push_back({id, *k, count});
      }
      continue;
    }
    found.insert(channel.topic);
    if (k == known.end()) {
      const std::string schema_name = schema ? schema->name : std::string("(none)");
      if (wanted.empty() && schema && is_foxglove_schema(schema->name)) {
        r.skipped_.push_back(fmt::format("{}: Foxglove visualisation channel ({}), not a DDS topic", channel.topic, schema->name));
        continue;
      }
      return fail(ErrorCode::kInvalidArgument,
                  fmt::format("{}: {}: not a topic of this build, schema '{}' (unknown): refusing the recording "
                              "(--topics plays the others)",
                              name, channel_name(channel), schema_name));
    }
    const std::string build_idl = schema ? idl::schema_idl(k->type_name) : std::string();
    if (auto ok = check_channel(name, channel, schema, *k, build_idl); !ok) return std::unexpected(ok.error());
    r.played_.push_back({id, *k, count});
    if (s != seen.end()) {
      r.start_ns_ = r.start_ns_ == 0 ? s->second.first : std::min(r.start_ns_, s->second.first);
      r.end_ns_ = std::max(r.end_ns_, s->second.last);
    }
  }
  if (auto ok = check_wanted(*r.reader_, name, wanted, found, options.missing_topics_ok, r.skipped_); !ok) {
    return std::unexpected(ok.error());
  }
  if (auto metadata = r.reader_->read_all_metadata(); metadata) {
    for (const auto& m : *metadata) {
      if (m.name == "run") r.run_info_ = m.metadata;
    }
  } else {
    return std::unexpected(metadata.error());
  }
  return r;
}

std::uint64_t Recording::played_messages() const {
  std::uint64_t n = 0;
  for (const auto& c : played_) n += c.messages;
  return n;
}

const PlayedChannel* Recording::channel(std::uint16_t channel_id) const {
  for (const auto& c : played_) {
    if (c.channel_id == channel_id) return &c;
  }
  return nullptr;
}

const PlayedChannel* Recording::channel(std::string_view topic) const {
  for (const auto& c : played_) {
    if (c.topic.topic == topic) return &c;
  }
  return nullptr;
}

const PlayedChannel* Recording::recorded_channel(std::string_view topic) const {
  if (const auto* c = channel(topic)) return c;
  for (const auto& c : unplayed_) {
    if (c.topic.topic == topic) return &c;
  }
  return nullptr;
}

Expected<std::uint64_t> Recording::read(const Callback& callback, const std::set<std::string>& topics) const {
  mcap::ReadOptions options;
  std::map<std::uint16_t, const PlayedChannel*> by_id;
  for (const auto* list : {&played_, &unplayed_}) {
    for (const auto& c : *list) {
      if (topics.empty() ? list == &played_ : topics.contains(c.topic.topic)) {
        options.channels.insert(c.channel_id);
        by_id[c.channel_id] = &c;
      }
    }
  }
  if (options.channels.empty()) return 0;
  std::uint64_t last = 0, delivered = 0;
  std::optional<Error> error;
  auto n = reader_->read_messages(
      [&](const mcap::MessageView& m) {
        if (m.log_time_ns < last) {  // the reader guarantees the order; a replay never breaks it
          error = Error{ErrorCode::kInvalidArgument,
                        fmt::format("{}: chunk at offset {}: a message logged at {} ns after one at {} ns: refusing to "
                                    "play out of order",
                                    path_.string(), m.chunk_offset, m.log_time_ns, last)};
          return false;
        }
        last = m.log_time_ns;
        const auto c = by_id.find(m.channel_id);
        ++delivered;
        return c == by_id.end() || callback(*c->second, m);
      },
      options);
  if (!n) return std::unexpected(n.error());
  if (error) return std::unexpected(*error);
  return delivered;
}

std::string describe(const Truncation& t, std::uint64_t start_ns) {
  std::string out = fmt::format("cut short: {}; {} bytes from offset {} lost", t.reason, t.lost_bytes, t.valid_end);
  if (t.lost_chunk_start_ns && t.lost_chunk_end_ns) {
    const auto rel = [&](std::uint64_t ns) {
      return start_ns > 0 && ns >= start_ns ? static_cast<double>(ns - start_ns) * 1e-9 : 0.0;
    };
    out += fmt::format(
        ", among them a chunk of messages logged {:.3f}-{:.3f} s after the first played one (how many it held is "
        "written only in it, in the message indexes after it and in the summary: unknown), and whatever the recorder had not yet written",
        rel(*t.lost_chunk_start_ns), rel(*t.lost_chunk_end_ns));
  } else {
    out += ", and whatever the recorder had not yet written";
  }
  return out;
}

}  // namespace vantage::replay
