#pragma once
// Where two recorded runs part (vantage_mcap diff): each iteration's requested motion, the
// JointTrajectory the coordinator sent after the iteration's scan, read from two recordings and
// compared exactly. Deterministic runs of one seed, and a run replayed from a recording
// (vantage_replay --as sensor_sim), send the same trajectories bit for bit (docs/deterministic.md).

#include <array>
#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "vantage/core/error.hpp"

namespace vantage::tools {

/// One JointTrajectory as sent.
struct RequestedMotion {
  std::vector<std::array<double, 6>> positions_rad;
  std::vector<std::array<double, 6>> velocities_rad_s;
  std::vector<double> time_from_start_s;
};

/// A recording read for the comparison.
struct RecordedRun {
  /// Iteration k is scan sequence k (its ScanRequest; a retried request repeats the number).
  std::uint64_t iterations = 0;
  /// By iteration: the trajectories sent after its scan request and before the next one, in the
  /// coordinator's order (publish time; normally at most one).
  std::map<std::uint64_t, std::vector<RequestedMotion>> motions;
};

/// Reads the scan requests and trajectories of `file` (an MCAP recording of a run). Errors name
/// the file and why (no such channel, a message that does not decode, what the reader refused).
Expected<RecordedRun> read_recorded_run(const std::filesystem::path& file);

struct Divergence {
  bool same = true;
  /// The first iteration whose requested motion differs (0 when the same); when every iteration
  /// both have is the same but one run has more, the first iteration only one of them has.
  std::uint64_t iteration = 0;
  std::uint64_t iterations_a = 0, iterations_b = 0;
  std::string reason;  ///< what differs there: "A moved, B did not", point counts, the joint and by how much
  /// At `iteration`, the largest |difference| of a trajectory point's joint angle (0 when the point
  /// counts differ or one run did not move).
  double max_joint_difference_rad = 0.0;
};

/// Compares iteration by iteration, every value exactly (bit for bit: -0 and 0 differ, NaN equals
/// only the same NaN).
Divergence compare_runs(const RecordedRun& a, const RecordedRun& b);

}  // namespace vantage::tools
