#pragma once
// The mapping service's logic without DDS: integrates range images (with the robot's own links
// filtered out) into the primary map, produces the encoded delta of each scan and snapshots for
// late joiners, keeps per-scan timing, and writes the final map as an OctoMap file. Robot geometry
// comes in through a callback so this library does not depend on kinematics.

#include <array>
#include <cstdint>
#include <deque>
#include <filesystem>
#include <functional>
#include <optional>
#include <span>
#include <vector>

#include "vantage/core/error.hpp"
#include "vantage/geometry/geometry.hpp"
#include "vantage/kinematics/collision_model.hpp"
#include "vantage/map/map_delta.hpp"
#include "vantage/sensor_model/scan_journal.hpp"
#include "vantage/map/probabilistic_map.hpp"
#include "vantage/map/scan_integrator.hpp"
#include "vantage/sensor_model/range_image.hpp"

namespace vantage::config {
class Node;
}

namespace vantage::kinematics {
class RobotCollisionModel;
}

namespace vantage::mapping {

using sensor_model::JournalContents;  // the journal is shared with nbv: common/sensor_model
using sensor_model::JournalScan;
using sensor_model::ScanJournal;

struct MappingSettings {
  map::IntegratorSettings integrator;      ///< ray casting (max range, bundling, threads)
  map::LogOddsSettings log_odds;           ///< hit/miss/clamping (OctoMap defaults)
  double self_filter_padding_m = kinematics::kSelfFilterPaddingM;  ///< added to the robot's spheres when filtering returns, m
  bool use_registered_pose = false;        ///< integrate at registration's corrected pose (waits for it)
  double registered_pose_timeout_s = 3.0;  ///< then integrate at the measured pose, s
  int snapshot_every_scans = 5;            ///< a snapshot after every N integrations (0: never by count)
  double snapshot_period_s = 10.0;         ///< and at least this often after a change (0: never by time), s
  bool delta_zstd = true;                  ///< zstd inside the delta encoding
  bool seed_start_free = true;             ///< mark the robot's volume at its first joint state free
  /// ... and its base interference contour: the column on the base (frame 1) over joint 1's whole
  /// range. It must be clear for the arm to turn at all (an installation requirement of any arm),
  /// yet the scanner can hardly ever see it: it lies behind and below the arm's own body.
  bool seed_base_sweep = true;
  /// Added to the robot's spheres when seeding: seeding frees voxels whose centre is inside a
  /// sphere, while planners count every voxel a sphere touches, so the seed must reach further
  /// (at least one voxel) for the start configuration to be known free, plus room to move, m.
  double seed_padding_m = 0.05;
  /// Added instead to the arm's spheres beyond the column (frames 2 .. 6 and the sensor): room
  /// for the first motions, which the scanner cannot see (it looks away from the arm). The start
  /// configuration must keep this clearance from every obstacle (docs/scenes.md), m.
  double seed_arm_padding_m = 0.10;
  /// Added to the base sweep's spheres: a voxel and a bit (the sweep is the robot's own contour,
  /// not room to move), m.
  double base_sweep_padding_m = 0.02;
  std::filesystem::path final_map;         ///< .bt/.ot written on shutdown and on request ("" = none)

  /// Reads the `mapping:` section (every key optional; unknown keys are errors). Throws ConfigError.
  static MappingSettings from_yaml(const config::Node& node);
};

/// What is seeded free before the first scan besides the robot's spheres (padded by
/// seed_padding_m): the arm's room to move and the base sweep, per MappingSettings, and the
/// mounting surface all of it stays above (a voxel above the base link's xy plane).
struct StartSeed {
  std::vector<map::Sphere> extra;
  std::optional<map::ScanIntegrator::HalfSpace> above;
};
StartSeed start_seed(const kinematics::RobotCollisionModel& robot, const kinematics::Joints& joints_rad,
                     const MappingSettings& settings, double voxel_m);

/// The robot's padded link spheres in the world frame for a joint state (kinematics in the node).
using RobotSpheresFn = std::function<void(const kinematics::Joints& joints_rad, std::vector<map::Sphere>& out_world)>;

/// What one update (scan or seed) produced, ready to publish.
struct UpdateOutcome {
  std::uint64_t sequence = 0;           ///< scan sequence (0 for the seed)
  std::uint64_t base_version = 0;
  std::uint64_t new_version = 0;
  std::size_t change_count = 0;
  std::vector<std::uint8_t> encoded;    ///< map::encode() bytes: the MapDelta payload
  map::ScanStats stats;
  double encode_ms = 0.0;
  bool pose_corrected = false;          ///< integrated at registration's pose
};

/// Running timing of one stage, seconds.
struct StageTiming {
  double last_s = 0, sum_s = 0, max_s = 0;
  std::uint64_t count = 0;
  void add(double s);
  double mean_s() const { return count ? sum_s / static_cast<double>(count) : 0.0; }
};

class MappingCore {
 public:
  MappingCore(const map::GridSpec& grid, const MappingSettings& settings, RobotSpheresFn robot_spheres = {});

  /// The version of the empty map (before any update). A process starting its versions from its
  /// start time lets replicas tell a restarted mapping service from an old one.
  void set_initial_version(std::uint64_t version);

  /// Marks the robot's volume at `joints_rad` free (the robot is there, so no obstacle is), its
  /// spheres padded by seed_padding_m, and `extra` as given (see start_seed); only above `above`
  /// (the mounting surface) when given. One version step.
  Expected<UpdateOutcome> seed_free(const kinematics::Joints& joints_rad, std::span<const map::Sphere> extra = {},
                                    const std::optional<map::ScanIntegrator::HalfSpace>& above = std::nullopt);
  /// The robot's fixed parts the scanner can see (its base, which the arm's sphere cover leaves
  /// out): returns inside them (padded like the arm's) are the robot, not obstacles.
  void set_fixed_robot_spheres(std::vector<map::Sphere> spheres) { fixed_robot_ = std::move(spheres); }
  /// Integrates one scan at its measured pose, or at `corrected` when given. Rejects (map
  /// unchanged) invalid images, duplicates of the last sequence, and non-finite corrected poses.
  Expected<UpdateOutcome> integrate(const sensor_model::RangeImage& image, const std::optional<geometry::Pose>& corrected = {});

  /// Integrates a journal's scans again, in order, at their poses (after the same initial version
  /// and seed): the map is then the journal writer's, log-odds and version. The scan taken again
  /// after a restart is integrated even when it has the journal's last sequence (the process may
  /// have died between the journal and the delta). Fails on the first scan that does not integrate.
  Expected<std::size_t> replay(const JournalContents& journal);

  /// Whole-map snapshot bytes (OccupancyMap::encode_snapshot) and the version they hold.
  std::vector<std::uint8_t> snapshot();
  /// True when the policy (every N scans / period since the last snapshot) asks for one.
  bool snapshot_due(double now_s) const;
  void mark_snapshot_published(double now_s);

  Expected<void> write_map(const std::filesystem::path& file) const;

  const map::ProbabilisticMap& map() const { return map_; }
  const MappingSettings& settings() const { return settings_; }
  std::uint64_t version() const { return map_.version(); }
  std::optional<std::uint64_t> last_sequence() const { return last_sequence_; }
  std::uint64_t rejected_count() const { return rejected_; }
  bool seeded() const { return seeded_; }
  const StageTiming& integrate_timing() const { return integrate_timing_; }
  const StageTiming& snapshot_timing() const { return snapshot_timing_; }

 private:
  MappingSettings settings_;
  map::ProbabilisticMap map_;
  map::ScanIntegrator integrator_;
  RobotSpheresFn robot_spheres_;
  std::vector<map::Sphere> fixed_robot_;
  std::vector<map::Sphere> spheres_;
  std::optional<std::uint64_t> last_sequence_;
  std::uint64_t rejected_ = 0;
  bool seeded_ = false;
  int scans_since_snapshot_ = 0;
  std::uint64_t snapshot_version_ = 0;
  double last_snapshot_s_ = -1e300;
  StageTiming integrate_timing_, snapshot_timing_;
};

/// Holds range images until registration's corrected pose for the same scan arrives, or a
/// timeout passes (then the measured pose is used). Without waiting, images are ready at once.
class PoseSync {
 public:
  PoseSync(bool wait_for_correction, double timeout_s, std::size_t max_pending = 8);

  void add_image(sensor_model::RangeImage image, double now_s);
  /// `pose` nullopt: registration failed for this scan, use the measured pose.
  void add_correction(std::uint64_t sequence, std::optional<geometry::Pose> pose, double now_s);

  struct Ready {
    sensor_model::RangeImage image;
    std::optional<geometry::Pose> corrected;
    bool timed_out = false;
  };
  /// Images ready to integrate, in arrival order.
  std::vector<Ready> pop_ready(double now_s);
  std::size_t pending() const { return pending_.size(); }
  std::size_t dropped() const { return dropped_; }

 private:
  struct Pending {
    sensor_model::RangeImage image;
    double arrived_s;
  };
  struct Correction {
    std::uint64_t sequence;
    std::optional<geometry::Pose> pose;
    double arrived_s;
  };
  bool wait_;
  double timeout_s_;
  std::size_t max_pending_;
  std::deque<Pending> pending_;
  std::deque<Correction> corrections_;
  std::size_t dropped_ = 0;
};

}  // namespace vantage::mapping
