#pragma once
// The NBV library's one parallel loop (the target-cone search, the candidates' overlap).

#include <atomic>
#include <cstddef>
#include <thread>
#include <vector>

namespace vantage::nbv::detail {

inline int thread_count(int requested) {
  if (requested > 0) return requested;
  const unsigned hc = std::thread::hardware_concurrency();
  return hc == 0 ? 1 : static_cast<int>(hc);
}

/// Runs body(worker, item) for items [0, n) on `threads` workers pulling items from a counter.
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
  for (int w = 1; w < threads; ++w) pool.emplace_back(work, w);
  work(0);
}

}  // namespace vantage::nbv::detail
