#include "vantage/core/work_clock.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace vantage {

const WorkClock& WorkClock::wall() {
  static const WorkClock clock(false);
  return clock;
}

std::int64_t WorkClock::to_ns(double s) {
  // A quarter of the range: deadlines computed as now + seconds(...) must not overflow either.
  constexpr double kMaxNs = static_cast<double>(std::numeric_limits<std::int64_t>::max() / 4);
  if (!(s > 0.0)) return 0;
  return static_cast<std::int64_t>(std::llround(std::min(s * 1e9, kMaxNs)));
}

WorkClock::duration WorkClock::seconds(double s) {
  return std::chrono::duration_cast<duration>(std::chrono::nanoseconds(to_ns(s)));
}

std::size_t WorkClock::fit(time_point deadline, std::size_t n, double item_s, std::size_t at_least) const {
  if (!deterministic_) return n;
  const time_point start = now();
  std::size_t k = 0;
  if (start <= deadline) {
    // Item i starts at start + i * item_ns (as past() counts): those not past the deadline.
    const std::int64_t item_ns = to_ns(item_s);
    const auto left_ns = std::chrono::duration_cast<std::chrono::nanoseconds>(deadline - start).count();
    k = item_ns <= 0 || left_ns / item_ns >= static_cast<std::int64_t>(n) ? n
                                                                           : static_cast<std::size_t>(left_ns / item_ns) + 1;
  }
  return std::min(n, std::max(k, at_least));
}

}  // namespace vantage
