#pragma once
// A replica of the mapping service's three-state map, fed by encoded deltas and snapshots (the
// bytes of the MapDelta / MapSnapshot messages). It applies deltas in order, detects a version
// gap, holds later deltas while it waits for a snapshot and catches up from them. No DDS here:
// the NBV and motion nodes call it from their own threads (not thread-safe; guard it).

#include <cstdint>
#include <deque>
#include <span>
#include <vector>

#include "vantage/core/error.hpp"
#include "vantage/map/map_delta.hpp"
#include "vantage/map/occupancy_map.hpp"

namespace vantage::map {

class MapReplica {
 public:
  enum class Outcome : std::uint8_t {
    kApplied,       ///< applied (and any held deltas that follow it)
    kStale,         ///< already at or past this version: ignored
    kHeld,          ///< a gap: held until a snapshot arrives (needs_snapshot() is true)
    kLoaded,        ///< snapshot loaded (held deltas applied on top)
  };

  /// `max_held` bounds the deltas kept while waiting for a snapshot (oldest dropped).
  explicit MapReplica(const GridSpec& spec = {}, std::size_t max_held = 64);

  /// Decodes and applies one delta. Errors (malformed bytes, bad indices) leave the map unchanged.
  Expected<Outcome> on_delta(std::span<const std::uint8_t> encoded);
  Expected<Outcome> on_delta(MapDelta delta);
  /// Loads a snapshot if it is newer than the map (or the map needs one), then the held deltas.
  Expected<Outcome> on_snapshot(std::span<const std::uint8_t> encoded);

  /// True after a gap until a snapshot repairs it. Ask the mapping service for one.
  bool needs_snapshot() const { return needs_snapshot_; }
  const OccupancyMap& map() const { return map_; }
  std::uint64_t version() const { return map_.version(); }
  std::size_t gaps_detected() const { return gaps_; }

 private:
  void drain_held();

  OccupancyMap map_;
  std::size_t max_held_;
  std::deque<MapDelta> held_;
  bool needs_snapshot_ = false;
  std::size_t gaps_ = 0;
};

}  // namespace vantage::map
