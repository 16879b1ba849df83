#pragma once
// The count of what one bound (a queue, cache or per-request table, docs/bounds.md) dropped, and
// when to say so: a flood must cost neither memory nor log space, so only the 1st to 10th drop
// and then the 100th, 1000th, ... are logged, each with the count so far.
#include <cstdint>

namespace vantage {

class DropCounter {
 public:
  /// Counts one drop; true when this one should be logged.
  bool count() {
    ++n_;
    if (n_ <= 10) return true;
    std::uint64_t p = 100;
    while (p < n_ && p <= UINT64_MAX / 10) p *= 10;
    return p == n_;
  }
  std::uint64_t total() const { return n_; }

 private:
  std::uint64_t n_ = 0;
};

}  // namespace vantage
