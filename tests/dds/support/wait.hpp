#pragma once
// The tests' one polling wait, for an event a test cannot be told of directly (a count a node
// keeps, a writer's liveliness, a process's state): polled until it holds or a bound passes. A
// test orders events by waiting for them, never by a fixed sleep; fixed sleeps are left only
// where they pace a publisher, and in the replay test, where nothing marks the event (another
// process's writer matching the test's reader), each saying why.

#include <chrono>
#include <thread>

namespace vantage::test {

/// Calls `done` every `period` until it returns true (then true) or `timeout` has passed (then
/// what one last call says), so a condition that holds at the deadline still counts.
template <typename Done>
bool wait_until(Done&& done, std::chrono::nanoseconds timeout,
                std::chrono::nanoseconds period = std::chrono::milliseconds(10)) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (!done()) {
    if (std::chrono::steady_clock::now() >= deadline) return done();
    std::this_thread::sleep_for(period);
  }
  return true;
}

}  // namespace vantage::test
