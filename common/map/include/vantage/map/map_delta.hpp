#pragma once
// A versioned change set of the three-state map: the voxels whose state changed in one update,
// sorted by linear index, tagged base_version -> new_version. encode() packs it into the bytes the
// MapDelta message carries; snapshots carry the whole map (see OccupancyMap::encode_snapshot).

#include <cstdint>
#include <span>
#include <utility>
#include <vector>

#include "vantage/core/error.hpp"
#include "vantage/map/grid.hpp"

namespace vantage::map {

struct MapDelta {
  std::uint64_t base_version = 0;  ///< the map version this delta applies to
  std::uint64_t new_version = 0;   ///< the version the map has after applying it
  /// (linear index, new state), strictly ascending by index.
  std::vector<std::pair<std::uint32_t, Occupancy>> changes;
};

struct EncodeOptions {
  bool zstd = true;           ///< compress the run list with zstd (when it makes it smaller)
  int zstd_level = 1;         ///< zstd level; 1 is fast and already gains 2-4x on run lists
};

/// Wire format (little endian, varints LEB128): "VMD1", flags (bit0 zstd), base, new, run count,
/// then per run: gap from the end of the previous run, ((length - 1) << 2 | state). With zstd the
/// part after the flags byte is one zstd frame.
std::vector<std::uint8_t> encode(const MapDelta& delta, const EncodeOptions& options = {});
/// What decode() accepts at most (docs/bounds.md): the run list after zstd (what its frame declares
/// is not trusted: memory follows what the frame holds), and the changes (8 bytes each: 256 MiB;
/// twice the voxels of the default 256^3 grid).
inline constexpr std::uint64_t kMaxDeltaRunBytes = std::uint64_t{256} << 20;
inline constexpr std::uint64_t kMaxDeltaChanges = std::uint64_t{32} << 20;
/// Rejects truncated or malformed input, unsorted/overlapping runs and unknown states, and a change
/// at an index >= `voxel_count` (a replica passes its grid's: a few bytes of runs past the grid
/// then cost nothing, not 32 Mi changes).
Expected<MapDelta> decode(std::span<const std::uint8_t> bytes, std::uint64_t voxel_count = kMaxDeltaChanges);

/// Header fields only (cheap: no run decoding), for routing and gap detection.
struct DeltaHeader {
  std::uint64_t base_version = 0;
  std::uint64_t new_version = 0;
};
Expected<DeltaHeader> peek_delta_header(std::span<const std::uint8_t> bytes);

}  // namespace vantage::map
