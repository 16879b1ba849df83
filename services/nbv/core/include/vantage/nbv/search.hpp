#pragma once
// The paper's NBV search (Section III-D, Algorithm 1): each target's observation cone is projected
// onto every position sphere as a spherical cap (silhouette sorted by phi, filled by theta
// intervals), each cap position is checked once for occlusion along the ranging ray, and the
// orientation cone around that ray (looked up per quantised ray direction) gets its viewpoint
// counters incremented. A brute-force reference over any subset of viewpoints sits beside it.

#include <cstdint>
#include <functional>
#include <span>
#include <vector>

#include <Eigen/Core>

#include "vantage/core/error.hpp"
#include "vantage/nbv/occlusion.hpp"
#include "vantage/nbv/viewpoint_space.hpp"

namespace vantage::nbv {

/// A surface patch to be scanned: a point and its unit normal (pointing to where it is seen from).
struct SearchTarget {
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
};

struct SearchSettings {
  double breakdown_angle_rad = 75.0 * ViewpointSpace::kPi / 180.0;  ///< observation cone half angle
  double fov_rad = ViewpointSpace::kPi / 4.0;  ///< full apex angle of the sensor cone (gaze cone = fov/2 half angle)
  double min_range_m = 0.06;                   ///< a target closer to the viewpoint is not seen, m
  double max_range_m = 3.0;                    ///< a target farther from the viewpoint is not seen, m
  int silhouette_samples = 64;   ///< points on each cap's silhouette circle
  int cap_padding_rows = 1;      ///< theta rows added on each side of a filled interval before the exact test
  int direction_bins = 32;       ///< cube-map bins per face edge for the orientation-cone lookup
  int threads = 0;               ///< worker threads; 0 = hardware concurrency
  OcclusionSettings occlusion;

  Expected<void> validate() const;
};

/// What one search did.
struct SearchStats {
  std::size_t targets = 0;
  std::uint64_t cap_positions = 0;     ///< (target, position) pairs inside the caps and range
  std::uint64_t occlusion_rays = 0;    ///< rays cast (one per such pair)
  std::uint64_t occluded = 0;          ///< of those, blocked
  std::uint64_t increments = 0;        ///< viewpoint counters incremented
  std::uint64_t orientation_tests = 0; ///< orientation cells tested (lookup lists include a margin)
  double caps_ms = 0.0;                ///< silhouettes and interval filling
  double count_ms = 0.0;               ///< occlusion and orientation counting
  double total_ms = 0.0;
};

class NbvSearch {
 public:
  /// Precomputes the orientation-cone lookup. Throws ConfigError on invalid settings.
  NbvSearch(const ViewpointSpace& space, const SearchSettings& settings);

  const ViewpointSpace& space() const { return space_; }
  const SearchSettings& settings() const { return settings_; }

  /// counts[v] = number of targets viewpoint v sees (size space().size()). `grid` may be null
  /// (no occlusion). Rejects non-finite targets or zero normals (kInvalidArgument, names the index).
  Expected<SearchStats> run(std::span<const SearchTarget> targets, const OcclusionGrid* grid,
                            std::vector<std::uint32_t>& counts) const;

  /// The viewpoint positions whose cap membership holds for one target on one sphere, by the
  /// silhouette fill followed by the exact test (for tests), as sorted position indices.
  std::vector<std::uint32_t> cap_positions(const SearchTarget& target, int sphere) const;

  /// Brute-force reference: for each listed viewpoint and each target, the four visibility tests
  /// (observation cone, range, gaze cone, and a ray cast from the viewpoint to the target with
  /// `blocked(from, to)`; null = no occlusion). counts[i] belongs to viewpoints[i].
  using SegmentBlocked = std::function<bool(const Eigen::Vector3d& from, const Eigen::Vector3d& to)>;
  std::vector<std::uint32_t> brute_force(std::span<const SearchTarget> targets,
                                         std::span<const std::uint32_t> viewpoints,
                                         const SegmentBlocked& blocked) const;

  /// Validates and normalises targets (finite position, non-zero finite normal).
  static Expected<std::vector<SearchTarget>> sanitize(std::span<const SearchTarget> targets);

 private:
  struct Interval {
    std::uint16_t lo;
    std::uint16_t hi;  // inclusive; lo > hi is empty
  };
  static constexpr int kIntervalsPerColumn = 2;
  void fill_cap(const SearchTarget& target, int sphere, Interval* columns) const;
  void scan_convert(const Eigen::Vector3d& q, double r, const Eigen::Vector3d& n, double* cross_all, const int* ncross,
                    Interval* columns) const;
  std::uint32_t direction_bin(float x, float y, float z) const;
  /// A worker's counters of run()'s phase 2.
  struct Tally {
    std::uint64_t cap_positions = 0, rays = 0, occluded = 0, increments = 0, tests = 0;
    char pad[24];  // keep workers' counters on separate cache lines
  };
  void count_unit(int s, int j, std::span<const SearchTarget> targets, const Interval* caps, const OcclusionGrid* grid,
                  std::uint32_t* counts, Tally& tally) const;

  const ViewpointSpace& space_;
  SearchSettings settings_;
  double cos_breakdown_;
  float cos_half_fov_;
  // Orientation-cone lookup: per direction bin, runs [start, start + length) of orientation cells
  // that may lie inside the gaze cone of any direction in the bin.
  std::vector<std::uint32_t> bin_offsets_;
  std::vector<std::uint16_t> run_start_;
  std::vector<std::uint16_t> run_length_;
};

}  // namespace vantage::nbv
