#pragma once
// The primary map the mapping service owns: quantised log-odds per voxel (int8, OctoMap's default
// hit/miss/clamping), with the three-state OccupancyMap derived from it and kept in step. Every
// update batch is one version step and returns the MapDelta of the voxels whose state changed.

#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "vantage/map/map_delta.hpp"
#include "vantage/map/occupancy_map.hpp"

namespace vantage::map {

/// A voxel bit set laid out brick by brick: the 8^3 voxels of brick b = bx + bdx * (by + bdy * bz)
/// are the 512 bits (one 64-byte cache line) from 512 * b, voxel (x, y, z) at bit
/// (x & 7) + 8 * (y & 7) + 64 * (z & 7) of its brick. The brick dims are padded to powers of two,
/// so a position is the three keys' bits interleaved (x, y, z each in a fixed bit field, `axis_bits`)
/// and a ray steps by incrementing one field in place. A ray's consecutive voxels mostly share a
/// line, where the linear layout puts every z step 8 KB away. Tracks which bricks may be non-empty
/// (`mask`), so that clearing and reading cost only what was written. Move-only; storage is kept
/// across reset() with an unchanged grid.
class BrickBits {
 public:
  static constexpr int kBrick = 8;

  /// Sizes for `spec` (all bits clear). Fails for a grid whose padded bit count exceeds 2^32.
  Expected<void> reset(const GridSpec& spec);
  const Eigen::Vector3i& dims() const { return dims_; }
  const Eigen::Vector3i& brick_dims() const { return bdims_; }
  std::size_t brick_count() const { return bricks_; }
  /// Bit position of voxel key (x, y, z) inside the grid: offset(0, x) + offset(1, y) + offset(2, z).
  std::uint32_t pos(int x, int y, int z) const {
    return off_[0][static_cast<std::size_t>(x)] + off_[1][static_cast<std::size_t>(y)] + off_[2][static_cast<std::size_t>(z)];
  }
  /// Per-axis position offsets (dims()[axis] entries).
  const std::uint32_t* offsets(int axis) const { return off_[axis].data(); }
  /// The bits of a position that hold key[axis]; pos = field(x) | field(y) | field(z).
  std::uint32_t axis_bits(int axis) const { return axis_mask_[axis]; }
  bool test(std::uint32_t p) const { return (words_[p >> 6] >> (p & 63)) & 1u; }
  /// Sets the bit and marks its brick; returns whether it was set before.
  bool test_and_set(std::uint32_t p) {
    std::uint64_t& w = words_[p >> 6];
    const std::uint64_t bit = std::uint64_t{1} << (p & 63);
    const bool was = (w & bit) != 0;
    w |= bit;
    mark_brick(p >> 9);
    return was;
  }
  void clear_bit(std::uint32_t p) { words_[p >> 6] &= ~(std::uint64_t{1} << (p & 63)); }
  /// Raw words (8 per brick). Writers that bypass test_and_set() call rebuild_mask() after.
  std::uint64_t* words() { return words_; }
  const std::uint64_t* words() const { return words_; }
  /// One bit per brick: set when the brick may hold set bits.
  std::span<const std::uint64_t> mask() const { return mask_; }
  bool brick_marked(std::size_t b) const { return (mask_[b >> 6] >> (b & 63)) & 1u; }
  void mark_brick(std::size_t b) { mask_[b >> 6] |= std::uint64_t{1} << (b & 63); }
  /// Recomputes the mask from the words (one pass over the lines).
  void rebuild_mask();
  /// ORs `other` (same grid) into this set and clears `other`; the mask is rebuilt on the way.
  void absorb(BrickBits& other);
  /// Clears every marked brick and the mask.
  void clear();
  /// Number of set bits (tests).
  std::size_t count() const;

 private:
  struct Free {
    void operator()(std::uint64_t* p) const;
  };
  Eigen::Vector3i dims_{0, 0, 0}, bdims_{0, 0, 0};
  std::size_t bricks_ = 0;
  std::vector<std::uint32_t> off_[3];
  std::uint32_t axis_mask_[3] = {0, 0, 0};
  std::unique_ptr<std::uint64_t[], Free> storage_;
  std::uint64_t* words_ = nullptr;
  std::vector<std::uint64_t> mask_;
};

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
  /// One version step from brick-ordered sets (hits win over misses), the integrator's path: reads
  /// only the marked bricks, writes the delta in ascending index order, clears both sets. Splits
  /// the work over `threads` (1 or 2) brick layers; same result either way. `misses_applied`, when
  /// given, receives the number of voxels that got a miss (not a hit).
  MapDelta update_bricks(BrickBits& hits, BrickBits& misses, int threads = 1, std::size_t* misses_applied = nullptr);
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
