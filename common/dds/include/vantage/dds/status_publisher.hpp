#pragma once
// The heartbeat every service publishes on vantage/status: state, progress, versions and per-stage
// timing, so a node stays thin: construct one, attach it to the wait loop, record stages.
//
//   StatusPublisher status(participant, "mapping", run_id);
//   status.attach(loop);                       // publishes every second
//   { auto timer = status.time("integrate"); integrate(scan); }
//   status.set_state(msg::kStateReady);

#include <chrono>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "vantage/dds/participant.hpp"
#include "vantage/dds/wait_loop.hpp"

namespace vantage::dds {

class StatusPublisher {
 public:
  /// Publishes the first heartbeat at once, with `run_id` (empty: a service outside any run).
  StatusPublisher(Participant& participant, std::string service, std::string run_id);
  /// Publishes a final kStateStopping and waits (<= 1 s) for it to be acknowledged.
  ~StatusPublisher();
  StatusPublisher(const StatusPublisher&) = delete;
  StatusPublisher& operator=(const StatusPublisher&) = delete;

  /// Publishes at once when the state or detail changes.
  void set_state(msg::ServiceState state, std::string detail = "");
  /// A service that learns its run from the traffic (the replay's sensor stand-in) changes it.
  void set_run_id(std::string run_id) { run_id_ = std::move(run_id); }
  void set_last_sequence(std::uint64_t sequence) { last_sequence_ = sequence; }
  void set_versions(std::uint64_t map_version, std::uint64_t model_version);
  void count_processed(std::uint64_t n = 1) { processed_ += n; }
  /// An input dropped at a bound (docs/bounds.md): published in rejected_count with the inputs
  /// validation rejected, so one field says what a flood cost the service.
  void count_dropped(std::uint64_t n = 1) { dropped_ += n; }
  /// An input of the service: its rejected_count() is added to the published rejected count, and
  /// until a writer is matched to it the status counts it in unmatched_inputs (a sample published
  /// before then is lost to this service, so a coordinator starts the run once every input is
  /// connected).
  template <typename T>
  void watch(const Reader<T>& reader) {
    inputs_.push_back({[&reader] { return reader.rejected_count(); }, [&reader] { return reader.matched() > 0; }});
  }
  /// An output of the service: the status lists its topic with the readers its writer has matched
  /// (on_publication_matched), and is published as soon as that count changes, so a peer can wait
  /// until the service sends to its reader. Throws std::logic_error beyond msg::kMaxOutputs.
  template <typename T>
  void watch_output(const Writer<T>& writer) {
    add_output(writer.topic_name(), [&writer] { return writer.matched(); });
  }
  /// Adds one timing sample of `stage` (created on first use; at most msg::kMaxStages stages).
  void record(const std::string& stage, double seconds);

  /// Times a scope into record().
  class ScopedTimer {
   public:
    ScopedTimer(StatusPublisher& owner, std::string stage)
        : owner_(owner), stage_(std::move(stage)), start_(std::chrono::steady_clock::now()) {}
    ~ScopedTimer() {
      owner_.record(stage_, std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count());
    }
    ScopedTimer(const ScopedTimer&) = delete;
    ScopedTimer& operator=(const ScopedTimer&) = delete;

   private:
    StatusPublisher& owner_;
    std::string stage_;
    std::chrono::steady_clock::time_point start_;
  };
  [[nodiscard]] ScopedTimer time(std::string stage) { return ScopedTimer(*this, std::move(stage)); }

  /// Publishes now.
  void publish();
  /// Publishes every `period` from `loop`, and as soon as an input's matching changes.
  void attach(WaitLoop& loop, std::chrono::nanoseconds period = std::chrono::seconds(1));
  msg::ServiceState state() const { return state_; }

 private:
  struct Stage {
    std::string name;
    double last_s = 0.0, sum_s = 0.0, max_s = 0.0;
    std::uint64_t count = 0;
  };
  Writer<msg::ServiceStatus> writer_;
  std::string service_;
  std::string run_id_;
  msg::ServiceState state_ = msg::kStateStarting;
  std::string detail_;
  std::uint64_t last_sequence_ = 0, map_version_ = 0, model_version_ = 0, processed_ = 0, dropped_ = 0;
  struct Input {
    std::function<std::uint64_t()> rejected;
    std::function<bool()> matched;
  };
  struct Output {
    std::string topic;
    std::function<std::size_t()> matched;
  };
  std::uint32_t unmatched_inputs() const;
  void add_output(std::string topic, std::function<std::size_t()> matched);
  std::vector<std::uint32_t> matched_outputs() const;
  std::vector<Input> inputs_;
  std::vector<Output> outputs_;
  std::uint32_t published_unmatched_ = 0;
  std::vector<std::uint32_t> published_outputs_;
  std::vector<Stage> stages_;
};

}  // namespace vantage::dds
