#pragma once
// The hardware sensor's process: a Hokuyo on SCIP 2.0 behind the sensor topics. A ScanRequest
// becomes a sweep: the motion service checks joint 6's half turn against the map (PlanRequest,
// kPlanSweep), the arm turns at the rate that gives `lines` lines over the turn while the
// scanner streams, and the lines are assembled into one RangeImage (services/scip/README.md).

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include "vantage/dds/participant.hpp"
#include "vantage/dds/status_publisher.hpp"
#include "vantage/dds/wait_loop.hpp"
#include "vantage/scip/driver.hpp"
#include "vantage/scip/sweep.hpp"

namespace vantage::scip::node {

struct NodeSettings {
  std::string run_id;
  SweepSettings sweep;                 ///< lines per sweep, lines missing allowed
  int attempts = 3;                    ///< sweeps tried per request before it is given up
  double reconnect_period_s = 2.0;     ///< between connection attempts while the device is away
  double plan_timeout_s = 10.0;        ///< the motion service's answer to the sweep's check
};

class ScipNode {
 public:
  ScipNode(dds::Participant& participant, Driver& driver, const kinematics::ArmModel& arm,
           const sensor_model::SensorSpec& image_spec, const NodeSettings& settings);
  ~ScipNode();
  /// Runs until SIGINT/SIGTERM.
  void run();
  std::uint64_t scans_published() const { return published_; }
  dds::WaitLoop& loop() { return loop_; }
  /// Waits until each of its writers (the images, and a sweep's plan requests and trajectories)
  /// has matched `count` readers (matching is one-sided): a sample written before is lost.
  bool wait_for_subscribers(std::size_t count, std::chrono::nanoseconds timeout) const {
    return images_.wait_for_matched(count, timeout) && plan_requests_.wait_for_matched(count, timeout) &&
           trajectories_.wait_for_matched(count, timeout);
  }

 private:
  struct Request {
    std::uint64_t request_id;
    std::uint64_t sequence;
    std::string run_id;
  };
  void on_request(const msg::ScanRequest& m);
  void worker();
  bool ensure_connected();
  Expected<void> prepare_turn(const Request& r, int attempt);
  Expected<void> start_turn(const Request& r, int attempt);
  Expected<void> send_and_wait(msg::JointTrajectory traj, double timeout_s);
  Expected<void> return_to_view(const Request& r);
  void publish(const Request& r, const sensor_model::RangeImage& image);

  Driver& driver_;
  const kinematics::ArmModel& arm_;
  sensor_model::SensorSpec image_spec_;
  NodeSettings settings_;
  dds::Reader<msg::ScanRequest> requests_;
  dds::Reader<msg::JointState> joints_;
  dds::Reader<msg::PlanResult> plans_;
  dds::Reader<msg::MotionResult> motions_;
  dds::Writer<msg::PlanRequest> plan_requests_;
  dds::Writer<msg::JointTrajectory> trajectories_;
  dds::Writer<msg::RangeImage> images_;
  dds::WaitLoop loop_;
  dds::StatusPublisher status_;

  std::mutex mutex_;
  std::condition_variable cv_;
  std::optional<Request> pending_;
  std::optional<std::uint64_t> busy_sequence_;
  std::map<std::uint64_t, msg::RangeImage> answered_;  // by sequence: a repeated request gets the same scan
  JointHistory history_, history_copy_;
  std::optional<kinematics::Joints> latest_q_;
  double latest_q_at_ = 0.0;
  std::map<std::uint64_t, msg::PlanResult> plan_results_;
  std::map<std::uint64_t, msg::MotionResult> motion_results_;
  std::uint64_t next_id_ = 0;
  std::uint64_t turn_id_ = 0;  // the trajectory of the sweep under way
  std::atomic<bool> stopping_{false};
  std::atomic<std::uint64_t> published_{0};
  SweepAxis axis_;
  std::optional<SweepGeometry> geometry_;
  std::vector<msg::TrajectoryPoint> scan_points_;  // the checked scanning turn of this attempt
  std::uint64_t plan_id_ = 0;
  std::optional<kinematics::Joints> view_q_;  // where the request found the arm: every sweep is centred there
  std::string plan_reason_;
  std::thread worker_;
};

}  // namespace vantage::scip::node
