#include "vantage/dds/wait_loop.hpp"

#include <atomic>
#include <csignal>

#include "vantage/logging/log.hpp"

namespace vantage::dds {
namespace {

std::atomic<bool> g_stop{false};
static_assert(std::atomic<bool>::is_always_lock_free, "the signal handler needs a lock-free flag");

extern "C" void on_stop_signal(int) { g_stop.store(true); }

constexpr std::chrono::milliseconds kStopPollPeriod{50};

}  // namespace

void install_signal_handlers() {
  struct sigaction action{};
  action.sa_handler = on_stop_signal;
  sigemptyset(&action.sa_mask);
  action.sa_flags = 0;
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);
}

bool stop_requested() { return g_stop.load(); }
void request_stop() { g_stop.store(true); }
void clear_stop() { g_stop.store(false); }

WaitLoop::WaitLoop(const Participant& participant) : notifier_(participant.notifier()) {}

void WaitLoop::every(std::chrono::nanoseconds period, std::function<void()> task, std::string name) {
  timers_.push_back(Timer{std::move(name), period, std::chrono::steady_clock::now() + period, std::move(task)});
}

bool WaitLoop::guarded(const std::string& name, const std::function<bool()>& step) {
  try {
    return step();
  } catch (const std::exception& e) {
    ++handler_failures_;
    logging::get("dds")->error("handler for {} threw: {}", name, e.what());
  } catch (...) {
    ++handler_failures_;
    logging::get("dds")->error("handler for {} threw a non-standard exception", name);
  }
  return true;  // it consumed a sample (or ran) even though it failed
}

std::size_t WaitLoop::spin_once(std::chrono::nanoseconds timeout) {
  std::size_t handled = 0;
  const std::uint64_t seen = notifier_->count();
  // Round-robin, one sample per reader per pass, so a flood on one topic cannot starve another.
  for (bool any = true; any && !stopped();) {
    any = false;
    for (auto& poller : pollers_) {
      if (guarded(poller.name, poller.take_one)) {
        any = true;
        ++handled;
      }
    }
    const auto now = std::chrono::steady_clock::now();
    for (auto& timer : timers_) {
      if (now >= timer.next) {
        timer.next = std::max(timer.next + timer.period, now);
        guarded(timer.name, [&] { timer.task(); return true; });
        ++handled;
      }
    }
  }
  if (handled > 0 || stopped()) return handled;
  // Nothing pending: sleep until data, the next timer, the stop poll or the timeout.
  auto wait = std::chrono::duration_cast<std::chrono::nanoseconds>(timeout);
  wait = std::min<std::chrono::nanoseconds>(wait, kStopPollPeriod);
  const auto now = std::chrono::steady_clock::now();
  for (const auto& timer : timers_) wait = std::min<std::chrono::nanoseconds>(wait, timer.next - now);
  if (wait.count() > 0) notifier_->wait_for(seen, wait);
  return handled;
}

void WaitLoop::run() {
  while (!stopped()) spin_once(std::chrono::milliseconds(500));
}

}  // namespace vantage::dds
