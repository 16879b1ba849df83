#pragma once
// The clock that bounded steps read their deadlines on (planning budgets, chunked checks, the work
// done while the arm moves). Normally the steady clock. In deterministic mode a work clock: it
// stands still but for the work charged to it, each unit at a fixed nominal cost, so that a budget
// buys the same work on any machine, loaded or not, and one seed gives one run
// (docs/deterministic.md).

#include <atomic>
#include <chrono>
#include <cstddef>
#include <cstdint>

namespace vantage {

class WorkClock {
 public:
  using Clock = std::chrono::steady_clock;
  using time_point = Clock::time_point;
  using duration = Clock::duration;

  /// The steady clock: what every bounded step reads outside deterministic mode.
  static const WorkClock& wall();

  explicit WorkClock(bool deterministic) : deterministic_(deterministic) {}
  WorkClock(const WorkClock&) = delete;
  WorkClock& operator=(const WorkClock&) = delete;

  bool deterministic() const { return deterministic_; }

  /// The steady clock's now; in deterministic mode a fixed epoch plus the work charged so far.
  time_point now() const {
    if (!deterministic_) return Clock::now();
    return time_point(std::chrono::nanoseconds(charged_ns_.load(std::memory_order_relaxed)));
  }

  /// Deterministic mode: `units` of work costing `nominal_s` each were done (now() advances);
  /// otherwise nothing. Thread-safe; only the sum counts, so parallel charges give one clock.
  void charge(double nominal_s, std::size_t units = 1) const {
    if (!deterministic_ || units == 0) return;
    charged_ns_.fetch_add(to_ns(nominal_s * static_cast<double>(units)), std::memory_order_relaxed);
  }

  /// Item `index` of a parallel loop that began at `start` (now() before it), its items costing
  /// `item_s` each: whether the loop is past `deadline` at that item. The steady clock's now; in
  /// deterministic mode by the index alone (start + index * item_s), so that which items run
  /// never depends on the threads' timing.
  bool past(time_point deadline, time_point start, std::size_t index, double item_s) const {
    if (!deterministic_) return Clock::now() > deadline;
    return start + std::chrono::nanoseconds(to_ns(item_s) * static_cast<std::int64_t>(index)) > deadline;
  }

  /// How many of `n` items costing `item_s` each fit before `deadline` from now (at least
  /// `at_least`, at most n): deterministic mode only; otherwise n (the items check the time).
  std::size_t fit(time_point deadline, std::size_t n, double item_s, std::size_t at_least = 0) const;

  /// `s` seconds as the clock's duration (saturating: a budget of 1e300 s is no deadline).
  static duration seconds(double s);

 private:
  static std::int64_t to_ns(double s);

  bool deterministic_;
  mutable std::atomic<std::int64_t> charged_ns_{0};
};

}  // namespace vantage
