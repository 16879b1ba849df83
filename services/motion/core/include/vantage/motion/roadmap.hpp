#pragma once
// SBIC-PRM (Yu and Gupta's sensor-based incremental construction of a probabilistic roadmap):
// a fixed set of random C-space samples classified against the map replica as free (roadmap
// nodes), unknown (the waiting list L) or occupied (dropped); candidate edges between k-nearest
// samples, checked when both ends are nodes. After each map delta only the samples and edges
// whose watched bricks changed are re-checked. OMPL (samplers, nearest neighbours) stays inside.

#include <chrono>
#include <cstdint>
#include <expected>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "vantage/core/work_clock.hpp"
#include "vantage/motion/workspace_checker.hpp"

namespace vantage::motion {

struct RoadmapSettings {
  std::size_t sample_count = 3000;   ///< random C-space samples placed at initialisation
  std::size_t neighbours = 10;       ///< candidate edges per sample: its k nearest samples
  double max_edge_rad = 2.0;         ///< longest candidate edge, joint-space Euclidean distance (rad)
  std::size_t connect_tries = 20;    ///< nearest samples tried when connecting a start or goal
  std::size_t connect_max = 4;       ///< connections kept per start/goal (distinct components first)
  std::uint32_t seed = 1;            ///< sampler seed (runs are reproducible)
  /// Self-collision of candidate edges never depends on the map: when the checker allows it
  /// (WorkspaceChecker::concurrent), a background thread precomputes it for every candidate edge
  /// after initialize() (the roadmap's offline part, as in Leven and Hutchinson's framework);
  /// an update needing an edge not yet done computes it itself. Results are identical.
  bool background_self_checks = true;
  /// Threads for the re-check loop of update/rebuild/add_samples (1 or 2): with 2 and a concurrent
  /// checker the checks of one round run on two threads and are applied in queue order.
  std::size_t threads = 2;
  /// Time an update() may spend on edge checks (0: no limit). Free edges the change touched are
  /// checked first; those it has no time for become inactive, the others keep their state
  /// (waiting or inactive: a query never uses them), and all are checked by work_deferred() or
  /// the next update. Free items near voxels a change took from free space are tested against
  /// those voxels for half the budget; free edges left untested then become inactive too.
  double update_budget_s = 0.0;
  /// work_deferred() drops the brick index's stale entries once there are more than twice the
  /// live ones of its last pass plus this many.
  std::size_t watch_compaction_slack = std::size_t{1} << 20;
  /// Deterministic mode (docs/deterministic.md): what each unit of work charges the work clock
  /// its deadlines are read on, s (about what it takes on two cores of the development machine).
  struct Work {
    double sample_check_s = 2.5e-5;  ///< a sample's map check (in chunks on two threads)
    double edge_check_s = 3.0e-4;    ///< an edge's map check, and its self-collision when needed
    double suspect_test_s = 3.0e-6;  ///< a free item tested against the voxels a change took from free space
    double motion_check_s = 4.0e-4;  ///< a query's straight-motion check (start or goal to a node)
    double expansions_s = 2.0e-4;    ///< 256 expansions of a query's A*
    double sample_add_s = 1.0e-4;    ///< linking one added sample to its nearest samples
  } work;
};

enum class SampleState : std::uint8_t { kNode, kWaiting, kDropped };
enum class EdgeState : std::uint8_t {
  kInactive,  ///< an endpoint is not a node (yet)
  kFree,      ///< checked free in the current map: usable
  kWaiting,   ///< touches unknown space: waits for a delta
  kBlocked,   ///< occupied or self-colliding: dropped
};

struct RoadmapStats {
  std::size_t samples = 0, nodes = 0, waiting = 0, dropped = 0;
  std::size_t edges = 0, free_edges = 0, waiting_edges = 0, blocked_edges = 0, inactive_edges = 0;
  std::size_t components = 0;        ///< connected components among nodes (free edges)
  std::size_t watches = 0;           ///< entries in the brick index
  std::size_t self_pending = 0;      ///< candidate edges whose self-collision is not known yet
};

/// What one map change touched, in bricks (see MapChecker::summarize).
struct BrickChange {
  std::vector<BrickId> changed;    ///< bricks where any voxel changed state
  std::vector<BrickId> lost_free;  ///< bricks where a voxel that was free became unknown or occupied
  /// Those voxels (brick, world centre), sorted by brick: free items in a lost_free brick are
  /// first tested against just these voxels and fully re-checked only when they touch one.
  std::vector<std::pair<BrickId, Eigen::Vector3f>> lost_voxels;
};

struct UpdateStats {
  std::size_t samples_checked = 0, edges_checked = 0;
  std::size_t free_items_suspect = 0;  ///< free nodes/edges in bricks that lost free voxels: tested against those voxels only, or left
  std::size_t free_edges_untested = 0;  ///< of those, free edges left untested (update_budget_s): unused until checked
  std::size_t self_checked = 0;       ///< edge self-collision checks done in this call (not precomputed)
  std::size_t edges_deferred = 0;     ///< edge checks left for later (update_budget_s)
  std::size_t samples_deferred = 0;   ///< waiting-sample checks left for later (update_budget_s)
  std::size_t nodes_added = 0, nodes_lost = 0, samples_dropped = 0;
  std::size_t edges_freed = 0, edges_lost = 0;
  double seconds = 0.0;
  double triage_s = 0.0;              ///< of `seconds`, before the checks: the watch lists fired and the suspects tested
  std::size_t watches_scanned = 0;    ///< watch-list entries of the changed bricks read by the triage
  std::size_t watches = 0;            ///< watch-list entries held after the update
  double edge_checks_s = 0.0;         ///< of `seconds`, the edge checks (free edges first, then the rest)
  std::size_t free_edges_checked = 0; ///< of edges_checked, free edges the change touched
  double work_s = 0.0;                ///< update() and work_deferred(): the call on the work clock (see Roadmap::clock)
};

enum class QueryFailure : std::uint8_t {
  kStartNotFree,       ///< the start configuration is not in known free space
  kStartNotConnected,  ///< no free straight motion from the start to any node
  kGoalsNotConnected,  ///< no free straight motion from any goal to any node
  kNoPath,             ///< connected, but in different components of the known-free roadmap
  kTimeout,
};
std::string_view to_string(QueryFailure failure);

struct QueryResult {
  std::vector<Joints> path;       ///< start, roadmap nodes, goal
  std::size_t goal_index = 0;     ///< which of the goals was reached
  double length_rad = 0.0;        ///< joint-space Euclidean length
};

class Roadmap {
 public:
  using Clock = std::chrono::steady_clock;

  /// `checker` and `clock` must outlive the roadmap. Limits in radians. Every deadline given to
  /// or derived by the roadmap (update_budget_s) is a point on `clock`, which its work charges.
  Roadmap(const WorkspaceChecker& checker, const Joints& lower_rad, const Joints& upper_rad,
          RoadmapSettings settings = {}, const WorkClock& clock = WorkClock::wall());
  ~Roadmap();
  Roadmap(const Roadmap&) = delete;
  Roadmap& operator=(const Roadmap&) = delete;

  /// Places the samples, builds the candidate graph and classifies everything against the
  /// checker's current map.
  UpdateStats initialize();
  /// Re-checks what the change can affect.
  UpdateStats update(const BrickChange& change);
  /// Re-checks everything (after a snapshot resynchronisation).
  UpdateStats rebuild();
  /// Checks the samples and edges an update left for later (update_budget_s), until `deadline`:
  /// the motion service calls it while the arm moves.
  UpdateStats work_deferred(Clock::time_point deadline = Clock::time_point::max());
  std::size_t deferred_edges() const;
  std::size_t deferred_samples() const;
  /// Adds a persistent sample (e.g. an executed goal, Algorithm 2's "Add q_g to the Roadmap").
  std::size_t add_sample(const Joints& q);
  /// Adds persistent samples in one round (e.g. local samples around the robot, where the map
  /// is known first); self-colliding ones are dropped. Returns the ids of the first and one past
  /// the last.
  std::pair<std::size_t, std::size_t> add_samples(std::span<const Joints> qs);

  /// Path from `start` to any of `goals` through free roadmap edges. Goals are expected free
  /// (the caller checked them); every returned segment was checked free in the current map.
  std::expected<QueryResult, QueryFailure> query(const Joints& start, std::span<const Joints> goals,
                                                 Clock::time_point deadline = Clock::time_point::max()) const;

  /// Nodes reachable from `start` (connected to it by a free motion, then free edges).
  std::vector<std::size_t> reachable_nodes(const Joints& start) const;

  RoadmapStats stats() const;
  const RoadmapSettings& settings() const;
  const WorkClock& clock() const;

  // Read access for exploration and tests.
  std::size_t sample_count() const;
  const Joints& sample(std::size_t i) const;
  SampleState sample_state(std::size_t i) const;
  /// World point of the unknown voxel that keeps a waiting sample waiting.
  Eigen::Vector3f sample_blocker(std::size_t i) const;
  std::size_t edge_count() const;
  std::pair<std::size_t, std::size_t> edge_ends(std::size_t e) const;
  EdgeState edge_state(std::size_t e) const;
  Eigen::Vector3f edge_blocker(std::size_t e) const;
  /// Candidate neighbours (edge ids) of a sample.
  std::span<const std::uint32_t> sample_edges(std::size_t i) const;
  /// Component id per sample (nodes only; -1 otherwise) and component sizes.
  void components(std::vector<int>& component_of, std::vector<std::size_t>& sizes) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace vantage::motion
