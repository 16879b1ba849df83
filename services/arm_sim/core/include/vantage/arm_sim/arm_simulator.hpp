#pragma once
// The simulated arm: executes joint trajectories within joint and velocity limits in simulated
// time, checks every executed motion against the ground-truth scene at a resolution finer than
// 5 mm of link travel, stops at the last safe configuration on a real collision, and reports its
// joints the way encoders would (calibration offset + Gaussian noise). Simulation only.
//
// Encoder model: the controller tracks commanded joints in ENCODER space, so the true joints are
// q_true = q_cmd - offset and the encoders read q_true + offset + noise = q_cmd + noise. The true
// joints (for the sensor simulator only) are therefore off the reported ones by the offset: the
// scanner pose computed from reported joints is off by a few millimetres, as on hardware.
// Defaults: |offset| uniform in [0.05, 0.15] deg per joint with a random sign, noise sigma 0.01 deg,
// giving a sensor pose error of ~1.3 mm / 0.2 deg on the KR5 and ~2.8 mm on large_6r (mean over
// random configurations; README.md). (0.02-0.05 deg offsets would give only ~0.5 / 1 mm.)

#include <cstdint>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "vantage/arm_sim/world_collision.hpp"
#include "vantage/core/error.hpp"
#include "vantage/kinematics/arm_model.hpp"

namespace vantage::arm_sim {

struct TrajectoryPoint {
  Joints positions_rad = Joints::Zero();   ///< commanded (encoder space)
  Joints velocities_rad_s = Joints::Zero();///< informational; execution interpolates positions linearly
  double time_from_start_s = 0.0;          ///< strictly increasing, first point at 0
};

struct Trajectory {
  std::vector<TrajectoryPoint> points;
};

struct EncoderSettings {
  double noise_sigma_rad = 0.01 * 3.14159265358979323846 / 180.0;    ///< Gaussian per reading and joint
  /// Fixed calibration offsets; nullopt: drawn per joint from the seed, |offset| uniform in
  /// [offset_min_rad, offset_max_rad] with a random sign.
  std::optional<Joints> calibration_offset_rad;
  double offset_min_rad = 0.05 * 3.14159265358979323846 / 180.0;
  double offset_max_rad = 0.15 * 3.14159265358979323846 / 180.0;
  std::uint64_t seed = 1;
  /// Deterministic mode (docs/deterministic.md): the noise is drawn once per rest (from the seed
  /// and the number of motions ended), not per reading, so that what the encoders read at rest
  /// does not depend on how often or when they were read.
  bool hold_noise = false;
};

struct ArmSimSettings {
  double check_resolution_m = 0.004;   ///< max link travel (bound) between two collision checks; must be < 0.005
  double start_tolerance_rad = 2e-3;   ///< first point vs the current commanded joints
  double velocity_tolerance = 1e-6;    ///< relative slack on the velocity limits
  double limit_tolerance_rad = 1e-9;   ///< slack on the position limits
  bool check_self_collision = true;
  EncoderSettings encoder;
};

enum class MotionOutcome : std::uint8_t { kReached = 0, kCollision = 1, kRejected = 2 };
std::string_view to_string(MotionOutcome outcome);

struct MotionReport {
  MotionOutcome outcome = MotionOutcome::kReached;
  std::string reason;                   ///< empty when reached
  std::vector<Contact> contacts;        ///< for a collision: the links involved
  Joints final_true_rad = Joints::Zero();
  double duration_s = 0.0;              ///< simulated execution time
  std::size_t checks = 0;               ///< collision checks performed
  double max_check_step_m = 0.0;        ///< largest travel bound between two consecutive checks
};

class ArmSimulator {
 public:
  /// `initial_true` must be within limits (throws ConfigError otherwise); it may be in collision
  /// (the first trajectory is then rejected, with the contacts as reason).
  ArmSimulator(kinematics::ArmModel arm, std::vector<geometry::TriangleMesh> world, std::vector<std::string> world_names,
               const ArmSimSettings& settings, const Joints& initial_true);

  /// Checks a trajectory without executing it: sizes, finiteness, times, limits, velocities, start.
  Expected<void> validate(const Trajectory& trajectory) const;
  /// Starts a trajectory. Returns a report immediately when it is rejected (the arm does not move).
  std::optional<MotionReport> start(const Trajectory& trajectory);
  /// Advances simulated time by dt; returns the report when the motion ends within this step.
  std::optional<MotionReport> advance(double dt_s);
  /// start() and advance() to the end.
  MotionReport execute(const Trajectory& trajectory);
  /// Stops the current motion where it is (reported as rejected with `reason`).
  std::optional<MotionReport> abort(std::string reason);

  bool busy() const { return active_.has_value(); }
  double time_s() const { return time_s_; }
  const Joints& true_joints() const { return q_true_; }
  Joints true_velocities() const;
  /// What the encoders read now: true + offset + fresh noise (advances the noise generator), or
  /// with EncoderSettings::hold_noise the noise drawn when the last motion ended.
  Joints reported_joints();
  /// Commanded (= noise-free encoder) joints: true + offset.
  Joints commanded_joints() const { return q_true_ + offset_; }
  const Joints& calibration_offset_rad() const { return offset_; }
  const kinematics::ArmModel& arm() const { return arm_; }
  const WorldCollision& world() const { return world_; }
  const ArmSimSettings& settings() const { return settings_; }

 private:
  struct Active {
    Trajectory trajectory;
    std::size_t segment = 0;  // between points[segment] and points[segment + 1]
    double tau_s = 0.0;       // time from start
    MotionReport report;
  };
  Joints command_at(const Active& a, double tau) const;
  // A motion ended (or none has begun): the noise held until the next one ends (hold_noise).
  void begin_rest();

  kinematics::ArmModel arm_;
  WorldCollision world_;
  ArmSimSettings settings_;
  Joints q_true_;
  Joints offset_;
  std::mt19937_64 rng_;
  std::uint64_t rests_ = 0;
  Joints held_noise_ = Joints::Zero();
  std::optional<Active> active_;
  double time_s_ = 0.0;
};

}  // namespace vantage::arm_sim
