#pragma once
// The sensor process: answers each ScanRequest with one RangeImage cast from the arm's TRUE joint
// state (simulation-only topic from arm_sim) and stamped with the REPORTED joint state and its
// forward kinematics. All work runs on the node's wait loop, never in a DDS callback.

#include <atomic>
#include <cstdint>
#include <optional>
#include <deque>
#include <set>
#include <string>

#include "vantage/core/drop_counter.hpp"
#include "vantage/dds/participant.hpp"
#include "vantage/dds/status_publisher.hpp"
#include "vantage/dds/wait_loop.hpp"
#include "vantage/sensor_sim/simulated_sensor.hpp"

namespace vantage::sensor_sim::node {

struct NodeSettings {
  std::string run_id;              ///< default run id (a request's own run id wins)
  double max_state_age_s = 2.0;    ///< a joint state older than this (receive time) is stale: the scan waits
  double state_wait_s = 5.0;       ///< how long a request waits for a fresh joint state before it is dropped
  bool true_from_reported = false; ///< no truth topic (hardware replay, no arm_sim): cast from the reported joints
  /// Deterministic mode (docs/deterministic.md): a scan waits for joint states at rest (zero
  /// velocities) received after its request (the arm publishes every 50 ms), never one from the
  /// motion the request follows, which may still be the latest when the request arrives.
  bool states_after_request = false;
  /// Scan requests waiting to be served (docs/bounds.md): one more is dropped, counted and logged
  /// (a run has one outstanding; a requester that times out sends it again).
  std::size_t max_pending_requests = 8;
  /// Request ids remembered as answered, so a repeated request is not scanned twice (oldest forgotten).
  std::size_t max_answered_ids = 1024;
};

class SensorSimNode {
 public:
  SensorSimNode(dds::Participant& participant, SimulatedSensor& sensor, const NodeSettings& settings);
  /// Runs until SIGINT/SIGTERM.
  void run();
  dds::WaitLoop& loop() { return loop_; }
  /// Waits (each up to `timeout`) until every output writer of this node has matched at least
  /// `count` readers: matching is one-sided (docs/architecture.md), so tests wait on this too.
  bool wait_for_subscribers(std::size_t count, std::chrono::nanoseconds timeout) const {
    return images_.wait_for_matched(count, timeout);
  }
  std::uint64_t scans_published() const { return published_.load(); }
  /// Joint states (reported and true, valid or refused) this node has taken in: a test waits on
  /// it to send a request only after a state.
  std::uint64_t joint_states_taken() const { return states_taken_.load(); }

 private:
  struct Pending {
    std::uint64_t request_id;
    std::uint64_t sequence;
    std::string run_id;
    double received_s;
  };
  void on_request(const msg::ScanRequest& m);
  void on_reported(const msg::JointState& m);
  void on_true(const msg::JointState& m);
  void serve();  // answers the pending request when the states are there

  SimulatedSensor& sensor_;
  NodeSettings settings_;
  dds::Reader<msg::ScanRequest> requests_;
  dds::Reader<msg::JointState> reported_;
  dds::Reader<msg::JointState> truth_;
  dds::Writer<msg::RangeImage> images_;
  dds::WaitLoop loop_;
  dds::StatusPublisher status_;
  std::optional<kinematics::Joints> q_reported_, q_true_;
  double reported_at_s_ = -1e9, true_at_s_ = -1e9;
  // arm_sim stamps the reported and the true state of one sample alike: a scan uses a pair, never
  // one state of a sample with the other of the sample before (a bunny scan so taken right after a
  // fast wrist motion was reported 8 mm / 5.1 deg off its true pose).
  std::uint64_t reported_stamp_ns_ = 0, true_stamp_ns_ = 0;
  bool reported_at_rest_ = false, true_at_rest_ = false;
  std::deque<Pending> pending_;
  std::set<std::uint64_t> answered_;
  std::deque<std::uint64_t> answered_order_;  // answered_ in the order answered, to forget the oldest
  DropCounter dropped_;
  std::atomic<std::uint64_t> published_{0};  // read by tests from another thread
  std::atomic<std::uint64_t> states_taken_{0};
  bool warned_no_truth_ = false;
};

}  // namespace vantage::sensor_sim::node
