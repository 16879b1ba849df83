#pragma once
// The primary map the mapping service owns: quantised log-odds per voxel (int8, OctoMap's default
// hit/miss/clamping), with the three-state OccupancyMap derived from it and kept in step. Every
// update batch is one version step and returns the MapDelta of the voxels whose state changed.

#include <cstdint>
#include <span>
#include <vector>

#include "vantage/map/map_delta.hpp"
#include "vantage/map/occupancy_map.hpp"

namespace vantage::map {

/// Log-odds model. Defaults are OctoMap's: P(hit) 0.7, P(miss) 0.4, clamping [0.1192, 0.971],
/// occupied when P >= 0.5.
struct LogOddsSettings {
  double prob_hit = 0.7;           ///< probability an endpoint voxel is occupied
  double prob_miss = 0.4;          ///< probability a traversed voxel is occupied
  double clamp_min_prob = 0.1192;  ///< lower clamp
  double clamp_max_prob = 0.971;   ///< upper clamp
  double occupied_prob = 0.5;      ///< occupied at or above this probability

  Expected<void> validate() const;
};

/// Log-odds quantised to 1/32 (OctoMap's hit 0.847 -> 27, miss -0.405 -> -13, clamps -2.0 -> -64,
/// 3.509 -> 112); kUnknownLogOdds marks never-observed voxels.
class ProbabilisticMap {
 public:
  static constexpr std::int8_t kUnknownLogOdds = -128;
  static constexpr double kLogOddsScale = 32.0;

  explicit ProbabilisticMap(const GridSpec& spec = {}, const LogOddsSettings& settings = {});

  const GridSpec& spec() const { return map_.spec(); }
  const LogOddsSettings& settings() const { return settings_; }
  std::uint64_t version() const { return map_.version(); }
  /// The derived three-state map (what replicas equal).
  const OccupancyMap& occupancy() const { return map_; }
  std::span<const std::int8_t> log_odds() const { return log_odds_; }
  /// Quantised log-odds of one voxel; kUnknownLogOdds if never observed.
  std::int8_t log_odds_at(std::uint32_t index) const { return log_odds_[index]; }
  double probability_at(std::uint32_t index) const;

  std::int8_t hit_q() const { return hit_q_; }
  std::int8_t miss_q() const { return miss_q_; }

  /// One version step: `hits` get a hit update, `misses` a miss update (an index in both counts as
  /// a hit only). Both must be ascending and in range. Returns the delta (possibly empty changes).
  MapDelta update(std::span<const std::uint32_t> hits, std::span<const std::uint32_t> misses);
  /// One version step from bit sets over the linear index (bit i of word i/64): hits win over
  /// misses. Clears both sets. Splits the work over `threads` (1 or 2) index ranges.
  MapDelta update_bits(std::span<std::uint64_t> hit_bits, std::span<std::uint64_t> miss_bits, int threads = 1);
  /// Sets one voxel's quantised log-odds directly (import); state derived. No version change.
  void set_log_odds(std::uint32_t index, std::int8_t value);
  void set_version(std::uint64_t version) { map_.set_version(version); }
  /// Three-state value of a quantised log-odds.
  Occupancy state_of(std::int8_t value) const {
    return value == kUnknownLogOdds ? Occupancy::kUnknown
                                    : (value >= occupied_q_ ? Occupancy::kOccupied : Occupancy::kFree);
  }
  std::int8_t clamp_min_q() const { return min_q_; }
  std::int8_t clamp_max_q() const { return max_q_; }

 private:
  std::int8_t apply_q(std::int8_t value, std::int8_t delta) const {
    const int base = value == kUnknownLogOdds ? 0 : value;
    const int v = base + delta;
    return static_cast<std::int8_t>(v < min_q_ ? min_q_ : (v > max_q_ ? max_q_ : v));
  }

  LogOddsSettings settings_;
  OccupancyMap map_;
  std::vector<std::int8_t> log_odds_;
  std::int8_t hit_q_, miss_q_, min_q_, max_q_, occupied_q_;
};

}  // namespace vantage::map
