#pragma once
// A run's recording: one MCAP file with a schema per message type (its OMG IDL), a channel per
// topic (CDR, with its QoS role), the run's metadata, the scene and robot files as attachments,
// and every message as it arrived. Chunks are flushed at least every flush period, so a recorder
// killed with -9 loses at most that much; close() writes the summary.

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "vantage/core/error.hpp"
#include "vantage/mcap/writer.hpp"
#include "vantage/recorder/message_queue.hpp"

namespace vantage::recorder {

/// One recorded topic.
struct ChannelSpec {
  std::string topic;            ///< e.g. "vantage/sensor/range_image"
  std::string type_name;        ///< fully qualified, e.g. "vantage::msg::RangeImage"
  std::string qos_role;         ///< the profile pair in config/dds/profiles.xml, e.g. "sensor_data"
  bool simulation_only = false; ///< ground truth that exists only in simulation
};

/// What the "run" Metadata record says.
struct RunInfo {
  std::string run_id;
  std::string scene;            ///< scene name
  std::string scene_file;
  std::string seed;
  std::string method;
  std::string robot;            ///< URDF file name or built-in arm name
  std::string version;          ///< project version and git describe
  std::string host;
  bool deterministic = false;   ///< the run was in deterministic mode (docs/deterministic.md)
};

struct RecordingOptions {
  mcap::WriterOptions writer;
  std::chrono::milliseconds flush_period{1000};  ///< the most a kill -9 may lose
};

/// Per channel: what was written.
struct ChannelCount {
  std::string topic;
  std::uint64_t messages = 0;
  std::uint64_t bytes = 0;  ///< payload bytes
};

class Recording {
 public:
  /// Creates (truncates) the file. Fails with the path and the reason.
  static Expected<Recording> create(const std::filesystem::path& file, const RecordingOptions& options = {});

  /// A channel for the topic; its schema (registered once per type) is the type's IDL
  /// (vantage::idl::schema_idl). Fails for a type no IDL file defines.
  Expected<std::uint16_t> add_channel(const ChannelSpec& spec);
  Expected<void> write_run_info(const RunInfo& info);
  /// The file's bytes as an Attachment named `name` (e.g. "scene/bunny.yaml").
  Expected<void> attach_file(const std::filesystem::path& file, const std::string& name, const std::string& media_type);
  /// A Metadata record, e.g. the recorder's summary just before close().
  Expected<void> write_metadata(const std::string& name, const std::map<std::string, std::string>& values);

  Expected<void> write(const RecordedMessage& message);
  /// Writes every message of `batch` in order, then flushes if the flush period has passed.
  Expected<void> write_batch(const std::vector<RecordedMessage>& batch);
  /// Writes the open chunk if the flush period has passed since the last one and it holds messages.
  Expected<void> flush_if_due();
  Expected<void> flush();
  /// flush(), then the summary. Idempotent.
  Expected<void> close();

  const std::filesystem::path& path() const { return path_; }
  std::uint64_t messages() const { return messages_; }
  std::uint64_t payload_bytes() const { return payload_bytes_; }
  /// Messages in chunks already in the file (what a kill -9 now would leave).
  std::uint64_t messages_in_file() const;
  std::uint64_t bytes_written() const;
  std::uint64_t chunks_written() const;
  std::vector<ChannelCount> channel_counts() const;

 private:
  Recording(std::filesystem::path path, mcap::Writer writer, const RecordingOptions& options);

  std::filesystem::path path_;
  mcap::Writer writer_;
  RecordingOptions options_;
  std::map<std::string, std::uint16_t> schemas_;  // by type name
  std::vector<ChannelCount> channels_;            // by channel id
  std::chrono::steady_clock::time_point last_flush_;
  std::uint64_t messages_ = 0, payload_bytes_ = 0;
};

}  // namespace vantage::recorder
