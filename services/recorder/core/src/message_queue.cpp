#include "vantage/recorder/message_queue.hpp"

#include <algorithm>

namespace vantage::recorder {

MessageQueue::MessageQueue(QueueLimits limits) : limits_(limits) {}

bool MessageQueue::push(RecordedMessage&& message) {
  {
    std::lock_guard lock(mutex_);
    const std::size_t size = message.data.size();
    if (closed_ || queue_.size() >= limits_.max_messages || bytes_ + size > limits_.max_bytes) {
      ++dropped_;
      ++dropped_by_channel_[message.channel];
      return false;
    }
    const auto now = std::chrono::duration_cast<std::chrono::nanoseconds>(
                         std::chrono::system_clock::now().time_since_epoch()).count();
    // Never backwards in file order, even if the system clock is stepped back.
    last_log_time_ns_ = std::max(last_log_time_ns_, static_cast<std::uint64_t>(std::max<std::int64_t>(now, 0)));
    message.log_time_ns = last_log_time_ns_;
    bytes_ += size;
    peak_bytes_ = std::max(peak_bytes_, bytes_);
    queue_.push_back(std::move(message));
  }
  cv_.notify_one();
  return true;
}

std::size_t MessageQueue::pop_all(std::vector<RecordedMessage>& out, std::chrono::nanoseconds timeout) {
  std::unique_lock lock(mutex_);
  cv_.wait_for(lock, timeout, [&] { return !queue_.empty() || closed_; });
  const std::size_t n = queue_.size();
  for (auto& m : queue_) out.push_back(std::move(m));
  queue_.clear();
  bytes_ = 0;
  return n;
}

void MessageQueue::close() {
  {
    std::lock_guard lock(mutex_);
    closed_ = true;
  }
  cv_.notify_all();
}

std::uint64_t MessageQueue::dropped() const {
  std::lock_guard lock(mutex_);
  return dropped_;
}

std::map<std::uint16_t, std::uint64_t> MessageQueue::dropped_by_channel() const {
  std::lock_guard lock(mutex_);
  return dropped_by_channel_;
}

std::size_t MessageQueue::peak_bytes() const {
  std::lock_guard lock(mutex_);
  return peak_bytes_;
}

std::size_t MessageQueue::queued_messages() const {
  std::lock_guard lock(mutex_);
  return queue_.size();
}

}  // namespace vantage::recorder
