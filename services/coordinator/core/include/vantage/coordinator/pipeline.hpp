#pragma once
// What the coordinator needs from the rest of the system, as plain types (docs/adr/0001). The
// node implements it over DDS (DdsPipeline); the unit tests with scripted answers. The comparison
// harness runs the whole system, so the coordinator (Algorithm 2) is the same code either way.

#include <array>
#include <chrono>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "vantage/core/error.hpp"
#include "vantage/core/explore_weights.hpp"
#include "vantage/core/plan_status.hpp"
#include "vantage/geometry/geometry.hpp"
#include "vantage/kinematics/arm_model.hpp"

namespace vantage::coordinator {

using kinematics::Joints;  // the one joint vector; the messages' arrays are converted in the node
using kinematics::kNumJoints;
using Seconds = std::chrono::duration<double>;

/// A scan, after mapping and registration have both processed it.
struct ScanOutcome {
  std::uint64_t sequence = 0;
  std::uint64_t map_version = 0;       ///< the map version that includes this scan
  std::uint64_t model_version = 0;     ///< the model version that includes this scan
  bool registered = false;             ///< registration accepted (false: fused at reported pose or held back)
  geometry::Pose T_world_sensor = geometry::Pose::Identity();  ///< where the scan was taken (registration's pose)
  std::string registration_note;       ///< why registration was refused, when it was
  double scan_s = 0.0;                 ///< acquisition (simulated scan) time
  double map_update_s = 0.0;           ///< integration into the workspace map
  double registration_s = 0.0;         ///< registration + fusion into the model
  double roadmap_update_s = 0.0;       ///< roadmap update after the map delta (reported by motion)
};

struct ViewCandidate {
  geometry::Pose T_world_sensor;       ///< z = viewing axis; roll about it is free
  int score = 0;                       ///< visible targets (paper), or the baseline's gain
  double overlap = 0.0;                ///< fraction of the view on already-modelled surface
};

struct ViewPlan {
  std::vector<ViewCandidate> candidates;  ///< best first
  int targets = 0;                        ///< open target points after the last scan
  double coverage_estimate = 0.0;         ///< from the model and map, never ground truth (0..1)
  double nbv_s = 0.0;                     ///< the search itself
  double target_update_s = 0.0;           ///< target extraction, normals, seen-target removal
};

using vantage::PlanStatus;  // how a motion request ended (vantage/core/plan_status.hpp)
using vantage::to_string;

struct Trajectory {
  std::vector<Joints> points;
  std::vector<double> time_from_start_s;
};

struct MotionPlan {
  PlanStatus status = PlanStatus::kFailed;
  std::string reason;
  int chosen_candidate = -1;           ///< index into the request's candidates (modelling phase)
  /// Candidates that can never be reached: no IK solution, or every IK goal collides (with the
  /// robot itself or with space known occupied, which stays so).
  std::vector<int> infeasible_candidates;
  Trajectory trajectory;
  geometry::Pose goal_T_world_sensor = geometry::Pose::Identity();  ///< the sensor pose the trajectory ends at
  double path_search_s = 0.0;
  /// The request on the planner's work clock: path_search_s again, or in deterministic mode the
  /// nominal work it did (the same on any machine).
  double work_s = 0.0;
  double roadmap_update_s = 0.0;       ///< the planner's last roadmap update, when it reports one here
  double joint_path_rad = 0.0;         ///< sum of |dq| along the path
  double cartesian_path_m = 0.0;       ///< sensor travel along the path
};

struct MotionOutcome {
  bool reached = false;
  bool collision = false;              ///< a real collision (simulation: against the ground truth)
  std::string reason;
  Joints final_joints = Joints::Zero();
  double motion_s = 0.0;
};

using vantage::ExploreWeights;  // what an exploration scan should resolve (vantage/core/explore_weights.hpp)

/// Ports to the services. Every call has a bounded wait; a timeout is an Error with kTimeout.
class Pipeline {
 public:
  virtual ~Pipeline() = default;
  /// Current measured joints of the arm.
  virtual Expected<Joints> joints(Seconds timeout) = 0;
  /// Scan now and wait until mapping and registration have both processed the scan.
  virtual Expected<ScanOutcome> scan(std::uint64_t sequence, Seconds timeout) = 0;
  /// Ask the view planner for candidates on the state that includes `scan`; with `near_radius_m`
  /// > 0 only from viewpoints that close to where the scan was taken.
  virtual Expected<ViewPlan> plan_views(const ScanOutcome& scan, int top_k, double near_radius_m, Seconds timeout) = 0;
  /// Plan to the first reachable of `candidates` (modelling phase).
  virtual Expected<MotionPlan> plan_to_views(const Joints& start, const std::vector<ViewCandidate>& candidates,
                                             std::uint64_t map_version, Seconds timeout) = 0;
  /// Plan an exploration view (C-space entropy) when no modelling view is reachable; the
  /// unreachable `candidates` tell the planner which unknown C-space matters most. kViewsOnly
  /// (modelling has stalled short of them): only what holds the candidates' goals back counts.
  virtual Expected<MotionPlan> plan_exploration(const Joints& start, const std::vector<ViewCandidate>& candidates,
                                                std::uint64_t map_version, Seconds timeout, ExploreWeights weights) = 0;
  virtual Expected<MotionOutcome> execute(const Trajectory& trajectory, Seconds timeout) = 0;
  /// True when the run should stop now (e.g. SIGINT).
  virtual bool stop_requested() const = 0;
};

}  // namespace vantage::coordinator
