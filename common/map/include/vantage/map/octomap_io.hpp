#pragma once
// OctoMap interoperability: write and read .bt (binary, free/occupied) and .ot (full log-odds),
// so the map opens in octovis and the octomap tools. The grid's origin must lie on OctoMap's voxel
// lattice (a multiple of voxel_m), which the default grid does. OctoMap headers stay in the .cpp.

#include <filesystem>

#include "vantage/core/error.hpp"
#include "vantage/map/occupancy_map.hpp"
#include "vantage/map/probabilistic_map.hpp"

namespace vantage::map {

/// Writes the map; the format follows the extension (.bt or .ot). Free voxels get the lower clamp,
/// occupied the upper; unknown voxels are absent. The tree is pruned. It is built top-down, one
/// leaf per aligned tree cube of one value, so the cost follows the pruned tree's size, not the
/// voxel count (a full 256^3 map with ~12 M free voxels: ~0.1-0.2 s instead of ~5 s per voxel).
Expected<void> write_octomap(const OccupancyMap& map, const std::filesystem::path& file);
/// As above with the map's own log-odds (kept exactly in .ot; .bt stores states only).
Expected<void> write_octomap(const ProbabilisticMap& map, const std::filesystem::path& file);
/// Reads a .bt or .ot file into a map over `spec` (version 0). Nodes outside the grid are dropped
/// (counted in the log); pruned nodes are expanded to voxels; log-odds requantised.
Expected<ProbabilisticMap> read_octomap(const std::filesystem::path& file, const GridSpec& spec = {},
                                        const LogOddsSettings& settings = {});

}  // namespace vantage::map
