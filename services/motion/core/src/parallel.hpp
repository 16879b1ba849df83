#pragma once
// fn(k) for k in [0, n) on this thread and, when `two`, one helper: the roadmap's re-checks and
// the exploration's per-view and per-candidate work are independent items of 0.05-5 ms each.
// fn must only write its own slot k. Items are taken in order from a shared counter, so each
// runs once; a helper that cannot be started leaves all of them to this thread.

#include <atomic>
#include <cstddef>
#include <system_error>
#include <thread>

namespace vantage::motion::detail {

template <class Fn>
void parallel_for(std::size_t n, bool two, Fn&& fn) {
  if (!two || n < 4 || std::thread::hardware_concurrency() < 2) {
    for (std::size_t k = 0; k < n; ++k) fn(k);
    return;
  }
  std::atomic<std::size_t> next{0};
  auto loop = [&] {
    for (std::size_t k; (k = next.fetch_add(1, std::memory_order_relaxed)) < n;) fn(k);
  };
  std::thread helper;
  try {
    helper = std::thread(loop);
  } catch (const std::system_error&) {  // no thread to be had: all on this one
  }
  loop();
  if (helper.joinable()) helper.join();
}

}  // namespace vantage::motion::detail
