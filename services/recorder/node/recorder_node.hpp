#pragma once
// The recorder process: joins the run's domain, subscribes to every topic (topics::for_each) with
// the topic's own reader QoS profile, and hands each sample, as raw CDR bytes, to the Recording.
// DDS listener threads only copy the sample into a bounded queue; the file is written on the
// node's own thread (spin_once / run).

#include <chrono>
#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "vantage/dds/participant.hpp"
#include "vantage/recorder/message_queue.hpp"
#include "vantage/recorder/recording.hpp"

namespace vantage::recorder::node {

struct NodeSettings {
  std::vector<std::string> topics;  ///< topic names to record; empty = every topic of topics.hpp
  std::string run_id;               ///< for the status heartbeat
  QueueLimits queue;
  std::chrono::milliseconds status_period{1000};
};

/// What a topic's subscription saw.
struct TopicCounts {
  std::string topic;
  std::uint64_t received = 0;  ///< samples taken from DDS
  std::uint64_t dropped = 0;   ///< of those, not queued (queue full, or after a write failure)
  std::uint64_t lost = 0;      ///< reported lost by DDS itself (SampleLostStatus)
  std::size_t matched = 0;     ///< writers matched now
};

class RecorderNode {
 public:
  /// Creates the channels in `recording` and the readers. Two participants on the domain of
  /// `options`: one reads every topic as raw bytes, the other publishes the status heartbeat (a
  /// participant has one type per name, and the raw type takes vantage::msg::ServiceStatus's).
  /// Throws ConfigError for an unknown topic name or a missing QoS profile.
  RecorderNode(const dds::ParticipantOptions& options, Recording& recording, const NodeSettings& settings);
  ~RecorderNode();
  RecorderNode(const RecorderNode&) = delete;
  RecorderNode& operator=(const RecorderNode&) = delete;

  /// Writes what has arrived (waiting at most `timeout` for something), flushes a chunk when its
  /// period has passed, publishes the status when due. Returns the number of messages written.
  std::size_t spin_once(std::chrono::nanoseconds timeout);
  /// spin_once until SIGINT/SIGTERM, then finish().
  void run();
  /// Deletes the readers (nothing more arrives) and writes everything still queued. Idempotent.
  void finish();

  /// Bounded wait until `topic` has at least `count` matched writers.
  bool wait_for_writers(std::string_view topic, std::size_t count, std::chrono::nanoseconds timeout) const;
  std::vector<TopicCounts> counts() const;
  std::uint64_t received() const;
  std::uint64_t dropped() const;
  std::uint64_t lost() const;
  /// True once a write to the file failed (the status says why; later samples are dropped).
  bool failed() const;
  int domain_id() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace vantage::recorder::node
