#pragma once
// The one parallel loop of the libraries: body(worker, item) for items [0, n) on `threads` workers
// pulling items from a shared counter, so each item runs once and the order of results is the
// caller's (each item writes only its own slot). Used for independent items of 0.05-5 ms (the
// roadmap's re-checks, the exploration's views and candidates, the NBV's targets and caps).

#include <atomic>
#include <cstddef>
#include <system_error>
#include <thread>
#include <vector>

namespace vantage {

/// `requested` workers, or all cores when 0 (at least 1).
inline int thread_count(int requested) {
  if (requested > 0) return requested;
  const unsigned hc = std::thread::hardware_concurrency();
  return hc == 0 ? 1 : static_cast<int>(hc);
}

/// Worker 0 is the calling thread. A worker thread that cannot be started leaves its share to the
/// others.
template <typename Body>
void parallel_for(int threads, std::size_t n, Body&& body) {
  std::atomic<std::size_t> next{0};
  auto work = [&](int worker) {
    for (std::size_t item; (item = next.fetch_add(1, std::memory_order_relaxed)) < n;) body(worker, item);
  };
  if (threads <= 1 || n <= 1) {
    work(0);
    return;
  }
  std::vector<std::jthread> pool;
  for (int w = 1; w < threads; ++w) {
    try {
      pool.emplace_back(work, w);
    } catch (const std::system_error&) {
      break;
    }
  }
  work(0);
}

}  // namespace vantage
