#include "vantage/recorder/recording.hpp"

#include <fmt/format.h>

#include <fstream>
#include <iterator>
#include <span>

#include "vantage/idl/schemas.hpp"

namespace vantage::recorder {
namespace {

std::span<const std::byte> as_bytes(const std::string& text) { return std::as_bytes(std::span(text.data(), text.size())); }

std::uint64_t now_ns() {
  return static_cast<std::uint64_t>(
      std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch()).count());
}

}  // namespace

Expected<Recording> Recording::create(const std::filesystem::path& file, const RecordingOptions& options) {
  auto writer = mcap::Writer::open(file, options.writer);
  if (!writer) return std::unexpected(writer.error());
  return Recording(file, std::move(*writer), options);
}

Recording::Recording(std::filesystem::path path, mcap::Writer writer, const RecordingOptions& options)
    : path_(std::move(path)), writer_(std::move(writer)), options_(options), last_flush_(std::chrono::steady_clock::now()) {}

Expected<std::uint16_t> Recording::add_channel(const ChannelSpec& spec) {
  auto it = schemas_.find(spec.type_name);
  if (it == schemas_.end()) {
    auto idl = idl::find_schema_idl(spec.type_name);
    if (!idl) return std::unexpected(idl.error());
    const std::uint16_t id = writer_.add_schema(spec.type_name, idl::kSchemaEncoding, as_bytes(*idl));
    it = schemas_.emplace(spec.type_name, id).first;
  }
  std::map<std::string, std::string> metadata = {{"qos_role", spec.qos_role}, {"dds_type", spec.type_name}};
  if (spec.simulation_only) metadata["simulation_only"] = "true";
  const std::uint16_t channel = writer_.add_channel(it->second, spec.topic, "cdr", metadata);
  if (channels_.size() <= channel) channels_.resize(std::size_t{channel} + 1);
  channels_[channel].topic = spec.topic;
  return channel;
}

Expected<void> Recording::write_run_info(const RunInfo& info) {
  return writer_.write_metadata("run", {{"run_id", info.run_id},
                                        {"scene", info.scene},
                                        {"scene_file", info.scene_file},
                                        {"seed", info.seed},
                                        {"method", info.method},
                                        {"robot", info.robot},
                                        {"version", info.version},
                                        {"host", info.host},
                                        {"deterministic", info.deterministic ? "true" : "false"}});
}

Expected<void> Recording::attach_file(const std::filesystem::path& file, const std::string& name,
                                      const std::string& media_type) {
  std::ifstream in(file, std::ios::binary);
  if (!in) return fail(ErrorCode::kIoError, fmt::format("{}: cannot read the file to attach", file.string()));
  const std::string content((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::error_code ec;
  const auto mtime = std::filesystem::last_write_time(file, ec);
  std::uint64_t created_ns = 0;
  if (!ec) {
    const auto system = std::chrono::file_clock::to_sys(mtime);
    created_ns = static_cast<std::uint64_t>(
        std::chrono::duration_cast<std::chrono::nanoseconds>(system.time_since_epoch()).count());
  }
  return writer_.write_attachment(name, media_type, now_ns(), created_ns, as_bytes(content));
}

Expected<void> Recording::write_metadata(const std::string& name, const std::map<std::string, std::string>& values) {
  return writer_.write_metadata(name, values);
}

Expected<void> Recording::write(const RecordedMessage& message) {
  if (auto ok = writer_.write(message.channel, message.sequence, message.log_time_ns, message.publish_time_ns,
                              std::as_bytes(std::span(message.data)));
      !ok) {
    return ok;
  }
  ++messages_;
  payload_bytes_ += message.data.size();
  if (message.channel < channels_.size()) {
    ++channels_[message.channel].messages;
    channels_[message.channel].bytes += message.data.size();
  }
  return {};
}

Expected<void> Recording::write_batch(const std::vector<RecordedMessage>& batch) {
  for (const auto& m : batch) {
    if (auto ok = write(m); !ok) return ok;
  }
  return flush_if_due();
}

Expected<void> Recording::flush_if_due() {
  if (std::chrono::steady_clock::now() - last_flush_ < options_.flush_period) return {};
  return flush();
}

Expected<void> Recording::flush() {
  last_flush_ = std::chrono::steady_clock::now();
  if (writer_.pending_messages() == 0) return {};
  return writer_.flush();
}

Expected<void> Recording::close() { return writer_.close(); }

std::uint64_t Recording::messages_in_file() const { return messages_ - writer_.pending_messages(); }
std::uint64_t Recording::bytes_written() const { return writer_.bytes_written(); }
std::uint64_t Recording::chunks_written() const { return writer_.statistics().chunk_count; }
std::vector<ChannelCount> Recording::channel_counts() const { return channels_; }

}  // namespace vantage::recorder
