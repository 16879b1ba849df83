#pragma once
// The arm process: takes JointTrajectory, executes it in simulated time (optionally scaled to wall
// time), publishes the measured JointState periodically and after every motion, the TRUE joint
// state on the simulation-only topic for the sensor simulator, and a MotionResult per trajectory.

#include <chrono>
#include <cstdint>
#include <optional>
#include <string>

#include <vantage/msg/arm.h>

#include "vantage/arm_sim/arm_simulator.hpp"
#include "vantage/dds/participant.hpp"
#include "vantage/dds/status_publisher.hpp"
#include "vantage/dds/wait_loop.hpp"

namespace vantage::arm_sim::node {

struct NodeSettings {
  std::string run_id;
  double time_scale = 1.0;       ///< simulated seconds per wall second; 0: every motion completes at once
  double state_period_s = 0.05;  ///< joint state publication period (wall time) [s]
};

class ArmSimNode {
 public:
  ArmSimNode(dds::Participant& participant, ArmSimulator& sim, const NodeSettings& settings);
  void run();
  std::uint64_t motions_done() const { return motions_done_; }

 private:
  void on_trajectory(const msg::JointTrajectory& message);
  void tick();
  void finish(const MotionReport& report);
  void reply(std::uint64_t request_id, const std::string& run_id, const MotionReport& report);
  void publish_state();

  ArmSimulator& sim_;
  NodeSettings settings_;
  dds::Reader<msg::JointTrajectory> trajectories_;
  dds::Writer<msg::JointState> joint_state_;
  dds::Writer<msg::JointState> true_state_;
  dds::Writer<msg::MotionResult> results_;
  dds::WaitLoop loop_;
  dds::StatusPublisher status_;
  struct Current {
    std::uint64_t request_id = 0;
    std::string run_id;
  };
  std::optional<Current> current_;
  std::chrono::steady_clock::time_point last_tick_;
  std::uint64_t motions_done_ = 0;
};

}  // namespace vantage::arm_sim::node
