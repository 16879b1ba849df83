#pragma once
// Goal selection and exploration on top of the SBIC-PRM roadmap (the paper's Section IV and
// Algorithm 2): view poses -> all closed-form IK solutions over several rolls about the viewing
// axis -> known-free goals -> a roadmap path, candidate after candidate, with a reason for each
// failure; and, when no modelling view is reachable, the exploration view that resolves the most
// C-space (weighted unknown samples, edges and goal configurations it would see).

#include <chrono>
#include <cstdint>
#include <expected>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "vantage/core/work_clock.hpp"
#include "vantage/geometry/geometry.hpp"
#include "vantage/kinematics/arm_model.hpp"
#include "vantage/motion/planning_world.hpp"
#include "vantage/motion/roadmap.hpp"
#include "vantage/sensor_model/range_image.hpp"

#include "vantage/core/error.hpp"
#include "vantage/core/explore_weights.hpp"
#include "vantage/core/plan_status.hpp"

namespace vantage::motion {

/// Outcome of a plan request (the planner returns kOk to kNothingToExplore).
using vantage::PlanStatus;
/// What an exploration scan should resolve.
using vantage::ExploreWeights;
using vantage::to_string;

/// A view pose to reach; when roll_free the planner may turn the sensor about its viewing axis
/// (the cone is symmetric), else only the given roll is used.
struct ViewGoal {
  geometry::Pose T_world_sensor = geometry::Pose::Identity();
  bool roll_free = true;
};

struct CandidateReport {
  std::size_t view_index = 0;
  PlanStatus status = PlanStatus::kOk;
  std::string reason;
  int ik_solutions = 0;    ///< over all rolls
  int free_goals = 0, unknown_goals = 0, colliding_goals = 0;
  int occluded_goals = 0;  ///< known free, but the arm's own links block the view (self_occlusion_range_m)
};

struct PlannerSettings {
  /// The sensor is a swept line scanner (services/scip): a view's goal, and an exploration
  /// view's configuration, must also let the sweep's turn of joint 6 pass known free
  /// (plan_sweep), or the scan there would be refused.
  bool swept_sensor = false;
  int rolls = 8;                     ///< rolls about the viewing axis per view, evenly over 2*pi
  std::size_t max_goals = 24;        ///< free goals per view passed to the roadmap (nearest first)
  double time_budget_s = 0.5;        ///< per modelling request; candidates after it report kTimeout
  double explore_time_budget_s = 2.0; ///< per exploration request (bunny: typically done in 0.2-0.5 s)
  bool simplify = true;              ///< OMPL shortcutting, every motion checked in known free space
  double simplify_time_s = 0.05;     ///< bound on simplification, s
  bool add_goal_to_roadmap = true;   ///< Algorithm 2: "Add q_g to the Roadmap" on success
  double rrt_fallback_s = 0.2;       ///< when no candidate's roadmap query succeeds: RRTConnect per unreached candidate (nearest goal) in order, s; 0: off
  /// ... at most this long per request in all: in five full runs it found 1 path in 62
  /// unreachable requests, and spent what the exploration that followed needed.
  double rrt_fallback_total_s = 0.1;
  /// Unreached views (known-free goals, no roadmap path) ranked before the chosen one, or all on
  /// failure, whose nearest free goals Plan::unreached_goals keeps for connect_goals(), and how
  /// many goals each.
  std::size_t unreached_views = 3;
  std::size_t unreached_goals_per_view = 2;
  /// A goal whose view is more than max_self_occlusion blocked by the arm's own links within this
  /// range (rays in the central cone) is no goal: the scan would see the robot, not the object.
  /// Below the views' standoff (nbv: 0.35 m and more; the chair's smallest viewing sphere is
  /// 0.25 m, for views from under its seat, where no link lies beyond the object), so links
  /// beyond the object do not count.
  double self_occlusion_range_m = 0.3;
  double max_self_occlusion = 0.34;
  std::size_t densify_candidates = 3;  ///< unreached candidates per request that get local samples and a second query
  /// The measured start may sit this far (per joint, rad) from a known-free roadmap node: the
  /// encoders' error about the planned goal the arm stopped at. The path then starts with that step.
  double start_tolerance_rad = 0.01;
  // Exploration gain (see README): sum of the weights of the unknown voxels the scan would see.
  std::size_t explore_candidates = 96;  ///< reachable nodes scored (seeded subset when more)
  std::size_t explore_views = 8;        ///< requested views whose unknown goals weigh in
  std::size_t explore_views_ranked = 64;  ///< requested views ranked for it (goals' link spheres in unknown space)
  double explore_view_order_weight = 0.25;  ///< rank added per place in the NBV order (spheres)
  std::size_t explore_goals_per_view = 3;  ///< unknown goals per view that weigh in (nearest the start)
  std::size_t explore_look_targets = 24;   ///< links' unknown places the sensor is aimed at from where it is
  int explore_path_samples = 4;             ///< configurations per unknown motion on a goal's route that weigh in
  /// A goal's route: the cheapest path through the roadmap with waiting samples and edges passable
  /// at this extra cost each (rad); its first explore_route_configs unknown configurations weigh in.
  double explore_unknown_cost_rad = 1.0;
  std::size_t explore_route_configs = 6;
  int explore_wrist_steps = 12;             ///< aimed views: wrist grid per joint (4, 5, 6): one turn about the start, or its range if less
  /// Exploration ranks views and scores candidates on this many threads (1 or 2) when the
  /// checker allows concurrent calls.
  std::size_t threads = 2;
  double focus_voxels = 100.0;         ///< goals with more unknown voxels left than this weigh less
  double view_weight = 100.0;           ///< a requested view whose goals' unknown voxels are all seen (first view)
  double cspace_weight = 0.1;           ///< scale of the waiting samples' and edges' weights (1 .. ~10 each)
  double unknown_voxel_weight = 0.0002;  ///< per unknown voxel the scan would see (tie-breaker)
  int visibility_ray_stride = 8;        ///< pixel stride of the gain's rays
  double visibility_range_m = 2.0;      ///< the gain's rays end here, m
  double min_view_change_m = 0.05;      ///< exploration views must move the sensor this far ...
  double min_view_change_rad = 0.17;    ///< ... or turn it this much
  /// Exploration's phases each get this fraction of what is left of the budget when they start,
  /// so that a slow one (ranking many views for a large arm) cannot leave nothing for those after
  /// it, and a short budget (what the iteration has left) still reaches every phase; each phase
  /// does its first item whatever the time. The path to the chosen view gets the rest.
  struct ExploreShares {
    double densify = 0.25;  ///< densifying the roadmap around an unprepared start (120 samples took 0.25-0.34 s on the chair)
    double rank = 0.3;      ///< ranking the requested views
    double weigh = 0.35;    ///< the unknown voxels of the ranked views' goals and routes
    double aim = 0.4;       ///< aiming wrist views at the look targets ...
    double score = 0.8;     ///< ... and scoring the candidates: both of what is left when aiming starts
  } explore_shares;
  /// How much the unknown voxel that keeps a roadmap item waiting weighs (times cspace_weight):
  /// what a scan that frees it opens up of the roadmap.
  struct ExploreItemWeights {
    double sample = 1.0;             ///< a waiting sample ...
    double sample_per_edge = 0.25;   ///< ... plus this per edge it would get to a node ...
    double sample_per_component = 0.25;  ///< ... plus this times log2(1 + size) of a component the start cannot reach
    double shortcut_edge = 0.5;      ///< a waiting edge within one component (a shortcut)
    double bridge_edge = 1.0;        ///< a waiting edge between components: this plus log2(1 + the smaller's size) ...
    double bridge_to_start = 2.0;    ///< ... times this when one of them is the start's
  } explore_item_weights;
  double explore_view_rank_decay = 0.25;  ///< the r-th ranked view weighs view_weight / (1 + decay * r): the best first
  double explore_goal_distance_weight = 0.1;  ///< a goal's rank adds this per rad from the start (ties go to the nearest)
  /// The best exploration views planned whatever the time, each query given explore_query_grace_s
  /// past the deadline at least: a retry of the request over the budget costs 0.4-0.5 s (a path
  /// can fail its final check).
  std::size_t explore_planned_whatever_the_time = 3;
  double explore_query_grace_s = 0.05;
  std::size_t local_samples = 120;      ///< samples added around the start per exploration request
  std::size_t query_local_samples = 24; ///< added around start and goals when a first query fails
  double local_travel_m = 0.4;          ///< their largest typical link travel (scales /1, /2, /4, /8), m
  std::uint32_t seed = 7;
  /// Deterministic mode (docs/deterministic.md): what each unit of work charges the work clock
  /// the budgets are read on, s (about what it takes on two cores of the development machine;
  /// the roadmap's own work is RoadmapSettings::work).
  struct Work {
    double ik_roll_s = 2.0e-5;       ///< closed-form IK of one roll of a view
    double goal_check_s = 2.0e-5;    ///< a goal's self-collision, map and self-occlusion tests
    double rank_view_s = 1.5e-3;     ///< exploration: ranking one requested view (its goals and their routes)
    double weigh_goal_s = 3.5e-3;    ///< exploration: one goal's unknown voxels and look targets
    double wrist_grid_s = 5.0e-3;    ///< exploration: the aimed views' wrist grid (forward kinematics)
    double aim_target_s = 1.0e-3;    ///< exploration: ordering the wrist grid for one look target
    double wrist_check_s = 3.0e-4;   ///< exploration: one aimed view's checks
    double score_s = 8.0e-4;         ///< exploration: scoring one candidate (its visibility rays)
    double shortcut_round_s = 5.0e-3;  ///< one round of OMPL's shortcutting (or vertex reduction)
    double path_check_s = 5.0e-4;    ///< the final known-free check of one path segment
    double rrt_iteration_s = 5.0e-4;   ///< one iteration of RRTConnect
  } work;
};

struct Plan {
  PlanStatus status = PlanStatus::kOk;
  std::string reason;
  std::vector<Joints> path;          ///< start first, goal last; empty unless kOk
  std::size_t view_index = 0;        ///< the view reached (view planning)
  double roll_rad = 0.0;             ///< roll about the viewing axis of the reached goal
  double length_rad = 0.0;           ///< joint-space Euclidean length
  bool exploration = false;
  double gain = 0.0;                 ///< exploration gain of the chosen view
  std::size_t gain_items = 0;        ///< unknown samples/edges/goals it would see
  std::vector<CandidateReport> candidates;
  /// Known-free goals of better views the roadmap did not reach, best view first (see
  /// MotionPlanner::connect_goals); empty for exploration.
  std::vector<Joints> unreached_goals;
  double seconds = 0.0;
  /// The request's time on the planner's work clock: `seconds` again, or in deterministic mode
  /// the nominal work it did (the same on any machine).
  double work_s = 0.0;
  std::uint64_t map_version = 0;
};

struct ConnectStats {
  std::size_t tried = 0;      ///< goals RRTConnect ran for
  std::size_t connected = 0;  ///< of them, goals the roadmap now reaches from the start
  std::size_t samples = 0;    ///< configurations of the paths added to the roadmap
  double seconds = 0.0;
  double work_s = 0.0;        ///< on the work clock (see Plan::work_s)
};

/// Joint-space trajectory with time stamps from the velocity limits.
struct JointTrajectory {
  std::vector<Joints> positions_rad;
  std::vector<double> time_from_start_s;
};
/// Each segment takes max_i |dq_i| / (speed_scale * vmax_i).
JointTrajectory time_parametrize(std::span<const Joints> path, const kinematics::JointLimits& limits,
                                 double speed_scale = 0.5);

class MotionPlanner {
 public:
  /// All references must outlive the planner. Budgets and deadlines are points on the roadmap's
  /// work clock (Roadmap::clock), which the planner's work charges too.
  MotionPlanner(const kinematics::ArmModel& arm, const PlanningWorld& world, Roadmap& roadmap,
                const sensor_model::SensorSpec& sensor, PlannerSettings settings = {});
  ~MotionPlanner();

  /// Algorithm 2: the first view (in the given order) with a known-free path from `start`.
  /// `start` is the measured configuration (see start_tolerance_rad).
  /// `budget_s` > 0 caps this request's time below settings' time_budget_s.
  Plan plan_to_views(const Joints& start, std::span<const ViewGoal> views, double budget_s = 0.0);
  /// An exploration view reachable from `start`; `views` are the modelling views it should unlock
  /// (their unknown IK goals weigh goal_weight each).
  /// `budget_s` > 0 caps this request's time below settings' explore_time_budget_s.
  /// `weights` kViewsOnly: only what holds the views' goals back counts (modelling has stalled
  /// short of them); a scan that sees none of it is no candidate (kNothingToExplore if none does).
  Plan plan_exploration(const Joints& start, std::span<const ViewGoal> views, double budget_s = 0.0,
                        ExploreWeights weights = ExploreWeights::kViewsAndRoadmap);

  /// Densifies the roadmap around `q` (local_samples of them) ahead of an exploration request
  /// from there, which then skips that step: the motion service calls it while the arm moves to
  /// the view it planned, so the next iteration does not wait for it. Stops at `deadline` (on
  /// the work clock; the end of the motion: past it, the next scan's registration and map update
  /// need the cores); false if it did, and the request from there then densifies as if unprepared.
  bool prepare_exploration_from(const Joints& q, std::chrono::steady_clock::time_point deadline =
                                                     std::chrono::steady_clock::time_point::max());

  /// RRTConnect from `from` to each of `goals` in turn (a plan's unreached_goals) until
  /// `deadline` (on the work clock); every path found joins the roadmap, densified so that its consecutive
  /// configurations are candidate edges. The roadmap's samples miss narrow ways in, such as
  /// between a chair's legs under its seat: the motion service calls this while the arm moves,
  /// so that the next request, from where the arm stops, finds the views the NBV still asks for.
  ConnectStats connect_goals(const Joints& from, std::span<const Joints> goals,
                             std::chrono::steady_clock::time_point deadline);

  /// The swept line scanner's turn (services/scip), joint 6 alone, within the limits and known
  /// free in the map all the way (checked like any path). When joint 6 turns the sensor about its
  /// viewing axis: by +-turn_rad (pi). When at right angles to it (the scenes' mount): to
  /// -(fov/2 + 2 deg), then through the cone to +(fov/2 + 2 deg) (or the mirror), centred on the
  /// start. kOk with the path, or why neither direction passed.
  Plan plan_sweep(const Joints& start, double turn_rad) const;
  /// Without a swept sensor, true; else whether plan_sweep from `q` would pass.
  bool sweep_possible(const Joints& q) const;
  /// Without a swept sensor, true; else whether the sweep's turn from `q` stays within joint 6's limits.
  bool sweep_within_limits(const Joints& q) const;

  /// Every segment of `path` is a known-free, self-collision-free motion in the current map.
  bool path_is_free(std::span<const Joints> path) const;
  /// IK goals of one view over the configured rolls (within limits), with the roll of each.
  std::vector<std::pair<Joints, double>> goals_for_view(const ViewGoal& view, const Joints& seed,
                                                        int* ik_status = nullptr) const;

  const PlannerSettings& settings() const { return settings_; }
  const WorkClock& clock() const { return clock_; }

 private:
  // The path without repeated points, simplified when the simplified one checks free (the
  // original checked otherwise); nullopt when neither passes the final known-free validation.
  // Callers use the result as it is: a long path's check (fine self-collision included) is costly.
  // Shortcutting stops at `deadline` too: a path found near the end of a request's budget took it
  // up to 0.07 s over, and two such overruns took a bunny iteration past its 1 s.
  std::optional<std::vector<Joints>> finish_path(std::vector<Joints> path,
                                                 std::chrono::steady_clock::time_point deadline =
                                                     std::chrono::steady_clock::time_point::max()) const;
  // The arm's own links block the view from `goal` (see self_occlusion_range_m); `spheres` are
  // the robot's at goal when the caller has them.
  bool self_occluded(const Joints& goal) const;
  bool self_occluded(const Joints& goal, std::span<const kinematics::Sphere> spheres) const;
  // Where a plan starts: `entry` is the measured configuration brought within the joint limits
  // (when within start_tolerance_rad of them), `from` is entry if known free, else the nearest
  // known-free roadmap node within start_tolerance_rad (the path then starts entry -> from).
  struct Start {
    Joints entry, from;
  };
  Expected<Start> resolve_start(const Joints& measured) const;
  // `center` and `count` seeded Gaussian samples around it (joint spread scaled by lever arms).
  std::vector<Joints> local_samples(const Joints& center, std::size_t count);
  // Adds `samples` to the roadmap in chunks of up to 5 until `deadline` (the first chunk whatever
  // the time when `first_chunk_always`): 100 samples take up to 0.2 s, too long to add past a
  // deadline. A chunk is cut to what the time left holds at the slowest rate measured so far.
  // Returns how many of `samples` (a prefix) were added.
  std::size_t add_samples_until(std::span<const Joints> samples, std::chrono::steady_clock::time_point deadline,
                         bool first_chunk_always);

  // One request each (view_planning.cpp, exploration.cpp): the state its steps share, over
  // what both share (planner_detail.hpp).
  class Request;
  class ViewRequest;
  class ExploreRequest;

  const kinematics::ArmModel& arm_;
  const PlanningWorld& checker_;
  Roadmap& roadmap_;
  const WorkClock& clock_;  // the roadmap's
  sensor_model::SensorSpec sensor_;
  PlannerSettings settings_;
  struct Simplifier;
  std::unique_ptr<Simplifier> simplifier_;
  std::uint32_t explore_round_ = 0;
  std::optional<Joints> prepared_from_;  // where the roadmap was last densified ahead of a request
  std::unique_ptr<sensor_model::RayTable> rays_;
};

/// OMPL's RRTConnect with the same validity (map + self-collision through `checker`), for the
/// benchmark: a path start -> goal or a failure, within `time_s`. On a deterministic `clock`,
/// `time_s` buys time_s / iteration_s iterations (at least one), charged to it as they run.
struct RrtResult {
  bool solved = false;
  std::vector<Joints> path;
  double length_rad = 0.0;
  double seconds = 0.0;
};
RrtResult rrt_connect(const WorkspaceChecker& checker, const kinematics::JointLimits& limits, const Joints& start,
                      const Joints& goal, double time_s, bool simplify, const WorkClock& clock = WorkClock::wall(),
                      double iteration_s = 5.0e-4);

/// Seeds OMPL's process-wide generator, from which every OMPL object without a seed of its own
/// draws (RRTConnect, path shortcutting, the nearest-neighbour structure's pivots): deterministic
/// mode calls it once, before any roadmap or planner exists. Otherwise OMPL seeds from the time.
void seed_ompl(std::uint32_t seed);

double path_length(std::span<const Joints> path);

}  // namespace vantage::motion
