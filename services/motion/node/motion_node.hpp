#pragma once
// The motion process: keeps a map replica from MapDelta/MapSnapshot, updates the SBIC-PRM roadmap
// after every delta (only what the delta can affect), and answers PlanRequest (views or explore)
// with PlanResult: a time-parametrised trajectory, or a status, a reason and one reason per goal.
// All work runs on the node's wait loop thread.

#include <chrono>
#include <deque>
#include <optional>
#include <string>

#include <vantage/msg/map.h>
#include <vantage/msg/motion.h>

#include "vantage/core/drop_counter.hpp"
#include "vantage/dds/participant.hpp"
#include "vantage/dds/status_publisher.hpp"
#include "vantage/dds/wait_loop.hpp"
#include "vantage/kinematics/collision_model.hpp"
#include "vantage/map/map_replica.hpp"
#include "vantage/motion/map_checker.hpp"
#include "vantage/motion/planner.hpp"
#include "vantage/motion/roadmap.hpp"
#include "vantage/scene/scene.hpp"

namespace vantage::motion_node {

struct NodeSettings {
  motion::RoadmapSettings roadmap;
  motion::PlannerSettings planner;
  double speed_scale = 0.5;           ///< fraction of each joint's velocity limit used by trajectories
  double max_version_wait_s = 10.0;   ///< a request for a map version not yet held waits at most this
  /// Requests waiting for a map version (docs/bounds.md): one more is refused at once with
  /// kPlanVersionUnavailable, counted and logged. A run has one requester waiting at a time.
  std::size_t max_pending_requests = 32;
  /// Share of the arm's motion time for RRTConnect to better views' unreached goals (the rest
  /// densifies and checks deferred edges); 0: off.
  double connect_share = 0.5;
  /// Deterministic mode (docs/deterministic.md): every budget and deadline is read on a work
  /// clock that only the planner's and the roadmap's work advance.
  bool deterministic = false;
  std::string run_id;
};

class MotionNode {
 public:
  MotionNode(dds::Participant& participant, const scene::SceneSetup& setup, const NodeSettings& settings);
  void run();

 private:
  struct Pending {
    msg::PlanRequest request;
    std::chrono::steady_clock::time_point deadline;
  };
  void on_delta(msg::MapDelta&& message);
  void on_snapshot(msg::MapSnapshot&& message);
  void on_request(msg::PlanRequest&& request);
  void serve_pending();
  void answer(const msg::PlanRequest& request);
  void work_while_moving(std::uint64_t request_id, const motion::Plan& plan, double motion_s);
  /// `log`: false for a refusal at a bound, which logs sparingly itself.
  void reply_status(const msg::PlanRequest& request, msg::PlanStatus status, const std::string& reason, bool log = true);
  // " (work 0.123 s)" in deterministic mode, for the log; else "".
  std::string work_note(double work_s) const;

  NodeSettings settings_;
  scene::SceneSetup setup_;
  kinematics::ArmModel arm_;
  kinematics::RobotCollisionModel robot_;
  map::MapReplica replica_;
  motion::MapChecker checker_;
  WorkClock clock_;  // the roadmap's and the planner's deadlines
  motion::Roadmap roadmap_;
  motion::MotionPlanner planner_;
  dds::Reader<msg::MapDelta> deltas_;
  dds::Reader<msg::MapSnapshot> snapshots_;
  dds::Reader<msg::PlanRequest> requests_;
  dds::Writer<msg::PlanResult> results_;
  dds::WaitLoop loop_;
  dds::StatusPublisher status_;
  std::deque<Pending> pending_;
  DropCounter refused_;  // requests refused because pending_ was full
  std::optional<msg::MapSnapshot> kept_snapshot_;  // deterministic mode: the latest, for a gap
  std::vector<motion::Joints> unreached_goals_;  // of the view requests since the arm last moved: connect_goals() then
};

}  // namespace vantage::motion_node
