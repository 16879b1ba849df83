// The map delta decoder (the bytes of a MapDelta message): decode(), peek_delta_header(), and a
// delta that decodes applied to a small map and to a replica, as nbv and motion apply them.
#include <cstddef>
#include <cstdint>
#include <span>

#include "vantage/map/map_delta.hpp"
#include "vantage/map/map_replica.hpp"
#include "vantage/map/occupancy_map.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::span<const std::uint8_t> bytes(data, size);
  (void)vantage::map::peek_delta_header(bytes);
  // Decoded against a 32^3 grid, as a replica decodes against its own: without one, 49 bytes of
  // runs decoded to 32 Mi changes (256 MB; over 30 s under the sanitizers, a timeout here).
  vantage::map::GridSpec spec;
  spec.dims = {32, 32, 32};
  auto delta = vantage::map::decode(bytes, spec.voxel_count());
  if (!delta) return 0;
  vantage::map::OccupancyMap map(spec);
  (void)map.apply(*delta);
  vantage::map::MapReplica replica(spec, 4);
  (void)replica.on_delta(bytes);
  return 0;
}
