#pragma once
// The node's own thread: a wait loop that takes samples from readers and runs their handlers and
// periodic tasks, off the DDS threads, until stop() or SIGINT/SIGTERM. A handler that throws is
// logged and the loop goes on: one bad message never ends a process.

#include <chrono>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "vantage/dds/participant.hpp"

namespace vantage::dds {

/// Installs SIGINT and SIGTERM handlers that request a stop of every WaitLoop (async-signal-safe:
/// they only set a flag, which loops poll at least every 50 ms).
void install_signal_handlers();
/// True after SIGINT/SIGTERM or request_stop().
bool stop_requested();
void request_stop();
/// Clears the process-wide stop flag (tests that run several loops in one process).
void clear_stop();

class WaitLoop {
 public:
  explicit WaitLoop(const Participant& participant);

  /// Runs `handler` on this loop's thread for each valid sample of `reader` (which must outlive
  /// the loop).
  template <typename T, typename Handler>
  void on(Reader<T>& reader, Handler handler) {
    pollers_.push_back(Poller{reader.topic_name(), [&reader, handler = std::move(handler)]() mutable {
                                auto sample = reader.take();
                                if (!sample) return false;
                                handler(std::move(*sample));
                                return true;
                              }});
  }
  /// Runs `task` every `period` (first run one period from now).
  void every(std::chrono::nanoseconds period, std::function<void()> task, std::string name = "timer");

  /// Handles everything pending, then waits at most `timeout` for more; returns the number of
  /// samples and tasks handled.
  std::size_t spin_once(std::chrono::nanoseconds timeout);
  /// Loops until stop() or stop_requested().
  void run();
  void stop() { stopped_ = true; }
  bool stopped() const { return stopped_ || stop_requested(); }
  std::uint64_t handler_failures() const { return handler_failures_; }

 private:
  struct Poller {
    std::string name;
    std::function<bool()> take_one;
  };
  struct Timer {
    std::string name;
    std::chrono::nanoseconds period;
    std::chrono::steady_clock::time_point next;
    std::function<void()> task;
  };
  bool guarded(const std::string& name, const std::function<bool()>& step);

  std::shared_ptr<Notifier> notifier_;
  std::vector<Poller> pollers_;
  std::vector<Timer> timers_;
  bool stopped_ = false;
  std::uint64_t handler_failures_ = 0;
};

}  // namespace vantage::dds
