#pragma once
// The paper's Algorithm 2 as an explicit state machine: scan; wait for the map and the model to
// include it; plan views; plan a path to the first reachable one (modelling phase) or an
// exploration view when none is; move; repeat until a termination criterion holds. Each state is
// a step that returns an event, the transitions are one table (coordinator.cpp), and each state's
// wait is bounded by the timeout its table row names. A failed step is retried or skipped with a
// reason, and a run never hangs.

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "vantage/coordinator/pipeline.hpp"

namespace vantage::coordinator {

/// Most candidates a request may carry (the messages' kMaxViewCandidates and kMaxPlanGoals).
inline constexpr int kMaxCandidates = 256;

struct CoordinatorSettings {
  /// View budget: scans taken, the first included. Chair runs end on their plateau at 114-131
  /// views (4 of 5 runs); bunny runs at 74-100.
  int max_views = 150;
  int top_k = 100;                     ///< candidates asked of the view planner per iteration
  /// When none of the top_k is reachable, candidates from viewpoints within this distance of the
  /// sensor are tried before exploring, m (0: off).
  double near_radius_m = 0.25;
  double near_min_score_fraction = 0.5;  ///< of the best candidate's score (targets seen)
  /// Planning budget of that second-choice request, s (the motion planner's own budget, 0.5 s,
  /// goes to the best views; most of it is spent when none of them is reachable).
  double near_plan_budget_s = 0.2;
  /// Planning compute one iteration may spend, s (0: no limit). The motion requests get what the
  /// stages before them left: the modelling ones all but explore_reserve_s, kept for the
  /// exploration request that follows when none of their views is reachable; the second-choice
  /// request is skipped when less than min_plan_budget_s would be left for it.
  double compute_budget_s = 1.0;
  double explore_reserve_s = 0.45;
  double min_plan_budget_s = 0.1;
  double budget_margin_s = 0.1;   ///< kept back for the stages' overrun of their deadlines (up to one check each)
  /// Deterministic mode (docs/deterministic.md): the budget is shared out from fixed figures, not
  /// measured times. The stages before the motion requests (registration, map, NBV, roadmap
  /// update) count as deterministic_stages_s whatever they took, each motion request as the work
  /// its planner reports (MotionPlan::work_s); the services do a fixed amount of work in this mode.
  bool deterministic = false;
  /// Between what they take in a bunny run's first iterations (0.15-0.20 s) and later (median
  /// 0.37-0.40 s: registration 0.08, NBV 0.12, map 0.01, roadmap update 0.15-0.20).
  double deterministic_stages_s = 0.25;
  /// Stop when the estimate grew < plateau_gain over this many modelling views and the targets
  /// did not grow. 6 ended bunny runs at 92-94 % still growing; 10 ended one at 94.1 % (the
  /// estimate can stay flat while the ground truth grows: 94.7 -> 97.2 % over 12 views of another).
  int plateau_views = 15;
  double plateau_gain = 0.005;         ///< fraction of coverage estimate
  double target_coverage = 0.995;      ///< stop when the estimate reaches this
  /// Modelling has stalled when the best estimate grew less than stall_gain over the last
  /// stall_views modelling views. Then, when the reachable view is not among the first
  /// stall_min_rank candidates (better views are out of reach), the iteration explores towards
  /// them instead, every other iteration at most (0 views: never).
  int stall_views = 3;
  double stall_gain = 0.002;
  int stall_min_rank = 5;
  /// The model has stopped growing when this many modelling scans in a row fused nothing into it
  /// (its version did not move): the progress line says so from then on, and a run that ends so
  /// says it in its termination and RunRecord::model_stalled (0: never).
  int model_stall_scans = 5;
  /// End the run when this many iterations in a row had no view candidate left (none sees a target
  /// with enough overlap, or all were taken or found infeasible): exploring then has nothing to
  /// open up (a teapot run spent its last 35 views so, 0 modelling). 0: never.
  int max_iterations_without_candidates = 3;
  int max_consecutive_failures = 4;    ///< iterations without a successful motion before giving up
  int retries = 1;                     ///< retries of a step that timed out
  double scan_timeout_s = 8.0;         ///< scan + map + registration (~0.2 s; a first range image lost to discovery is retried after this)
  double view_timeout_s = 20.0;
  double plan_timeout_s = 30.0;
  double motion_timeout_s = 120.0;
  double same_view_m = 0.03;           ///< a candidate this close to a view taken before ...
  double same_view_rad = 0.1;          ///< ... and looking this nearly the same way is dropped
};

enum class Phase : std::uint8_t { kModelling, kExploration };
std::string_view to_string(Phase phase);

enum class State : std::uint8_t { kScan, kPlanViews, kPlanModelling, kPlanExploration, kMove, kDone };
std::string_view to_string(State state);
/// What a state's step ended with, the transition table's input: kOk its work done;
/// kNoModellingView planning goes on to exploration; kRetry the iteration ends without a motion
/// (scan again from where the arm is: the map may have grown, or the NBV lacked the scan); kEnd a
/// termination criterion, a failure or a stop request.
enum class StepEvent : std::uint8_t { kOk, kNoModellingView, kRetry, kEnd };
/// The state that follows `from` on `event` (the table in coordinator.cpp; kDone for a pair it lacks).
State next_state(State from, StepEvent event);

/// One iteration of Algorithm 2, with the paper's Table I stages.
struct IterationRecord {
  int iteration = 0;                   ///< 1-based
  Phase phase = Phase::kModelling;     ///< how the view that follows this scan was chosen
  std::uint64_t scan_sequence = 0;
  int targets = 0;
  double coverage_estimate = 0.0;
  bool registered = false;
  std::uint64_t map_version = 0;       ///< after this scan
  std::uint64_t model_version = 0;     ///< after this scan (and any held-back scans it let in)
  /// Modelling scans in a row, up to this one, after which the model version did not move.
  int modelling_scans_unfused = 0;
  std::string note;                    ///< why a step failed or was skipped, when one did
  // Table I stages, seconds.
  double scan_s = 0.0;
  double registration_s = 0.0;         ///< registration / integration into the model
  double nbv_s = 0.0;
  double target_update_s = 0.0;
  double map_update_s = 0.0;
  double roadmap_update_s = 0.0;
  double path_search_s = 0.0;
  double motion_s = 0.0;
  double iteration_s = 0.0;            ///< wall time of the whole iteration
  double planning_compute_s() const {  ///< everything but the scan itself and arm motion
    return registration_s + nbv_s + target_update_s + map_update_s + roadmap_update_s + path_search_s;
  }
  // The motion that follows this scan.
  bool moved = false;
  double joint_path_rad = 0.0;
  double cartesian_path_m = 0.0;
  geometry::Pose T_world_view = geometry::Pose::Identity();  ///< the view moved to (when moved)
  Trajectory trajectory;
};

struct RunRecord {
  std::vector<IterationRecord> iterations;
  std::string termination;             ///< why the run ended
  bool aborted = false;                ///< ended by a failure or a stop request, not a criterion
  int collisions = 0;                  ///< real collisions reported by the arm
  int registration_failures = 0;
  int exploration_views = 0;
  /// Scans that were never fused into the model: neither registered nor, as a last resort, fused
  /// at their reported pose (scans taken less the model's version: each fusion adds one).
  int scans_never_fused = 0;
  /// Of the scans taken from modelling views (which are meant to see the object), those after
  /// which the model's version did not move; and how many such scans there were.
  int modelling_scans_unfused = 0;
  int modelling_scans = 0;
  /// The run ended while its model had stopped growing (CoordinatorSettings::model_stall_scans):
  /// what it modelled is not what its estimate says.
  bool model_stalled = false;
  double total_s = 0.0;
};

/// Where a coordinator started again goes on from (docs/contracts.md, "What a restart loses"): the
/// iterations the one before it recorded (its run.json) and the first scan sequence that no
/// process can have taken yet (the iteration in flight when it died may have taken one).
struct Resume {
  RunRecord done;
  std::uint64_t next_scan_sequence = 1;
};

/// From what `done` records, what a run's totals say: registration failures and exploration
/// views (the saved totals of an unfinished run are not kept up to date).
void recount(RunRecord& done);

class Coordinator {
 public:
  using ProgressFn = std::function<void(const IterationRecord&)>;
  Coordinator(Pipeline& pipeline, CoordinatorSettings settings, ProgressFn progress = {});

  /// Runs Algorithm 2 to a termination criterion, a failure, or a stop request; from `resume` when
  /// given. What `resume` does not hold starts afresh: the views the motion planner found
  /// infeasible (asked again), the count of iterations without a candidate.
  RunRecord run(const std::optional<Resume>& resume = std::nullopt);
  State state() const { return state_; }

 private:
  struct RunState;  // what the steps of one run share (coordinator.cpp)
  using Event = StepEvent;
  // One step per state; each returns the event that picks the next state.
  Event scan(RunState& rs);
  Event plan_views(RunState& rs);
  Event plan_modelling(RunState& rs);
  Event plan_exploration(RunState& rs);
  Event move(RunState& rs);
  // plan_modelling's second choice (views near the sensor) and its exploration when modelling stalls.
  void try_near_views(RunState& rs);
  // A modelling request over `candidates`; the views it finds infeasible are ruled out.
  Expected<MotionPlan> request_views(RunState& rs, const std::vector<ViewCandidate>& candidates, Seconds budget);
  void explore_if_stalled(RunState& rs);
  void end_iteration(RunState& rs);
  void finish(RunState& rs, std::string why, bool aborted);
  Seconds bound() const;            // the current state's timeout
  template <typename T, typename F>
  Expected<T> with_retries(F&& step);
  bool plateaued(const std::vector<IterationRecord>& done) const;

  Pipeline& pipeline_;
  CoordinatorSettings settings_;
  ProgressFn progress_;
  State state_ = State::kScan;
};

}  // namespace vantage::coordinator
