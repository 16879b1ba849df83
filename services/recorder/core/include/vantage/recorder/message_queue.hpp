#pragma once
// The hand-over between the DDS threads that receive samples and the recorder's own thread that
// writes them: a bounded queue that never blocks a producer. When it is full the sample is dropped
// and counted (the recorder must never slow the pipeline by back-pressure on a reliable writer).

#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <map>
#include <mutex>
#include <vector>

namespace vantage::recorder {

/// One received sample, as it travelled: `data` is the serialized payload including its 4-byte
/// CDR encapsulation header.
struct RecordedMessage {
  std::uint16_t channel = 0;
  std::uint32_t sequence = 0;         ///< the writer's sequence number (low 32 bits)
  std::uint64_t log_time_ns = 0;      ///< reception, system clock (set by MessageQueue::push)
  std::uint64_t publish_time_ns = 0;  ///< the writer's source timestamp
  std::vector<std::uint8_t> data;
};

struct QueueLimits {
  std::size_t max_bytes = std::size_t{512} << 20;  ///< payload bytes queued (~2,000 range images)
  std::size_t max_messages = 100000;
};

class MessageQueue {
 public:
  explicit MessageQueue(QueueLimits limits = {});

  /// Stamps the log time (under the lock, so queue order is log-time order across the DDS threads)
  /// and queues the message. False when full or closed: the message is dropped and counted.
  bool push(RecordedMessage&& message);
  /// Moves every queued message into `out` (appended), waiting at most `timeout` for the first.
  /// Returns how many were moved.
  std::size_t pop_all(std::vector<RecordedMessage>& out, std::chrono::nanoseconds timeout);
  /// Refuses further pushes (they count as dropped) and wakes a waiting pop_all.
  void close();

  std::uint64_t dropped() const;
  std::map<std::uint16_t, std::uint64_t> dropped_by_channel() const;
  /// The most payload bytes ever queued at once.
  std::size_t peak_bytes() const;
  std::size_t queued_messages() const;

 private:
  QueueLimits limits_;
  mutable std::mutex mutex_;
  std::condition_variable cv_;
  std::deque<RecordedMessage> queue_;
  std::size_t bytes_ = 0, peak_bytes_ = 0;
  bool closed_ = false;
  std::uint64_t last_log_time_ns_ = 0;
  std::uint64_t dropped_ = 0;
  std::map<std::uint16_t, std::uint64_t> dropped_by_channel_;
};

}  // namespace vantage::recorder
