// The map snapshot decoder (the bytes of a MapSnapshot message), as a replica loads one.
#include <cstddef>
#include <cstdint>
#include <span>

#include "vantage/map/map_replica.hpp"
#include "vantage/map/occupancy_map.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::span<const std::uint8_t> bytes(data, size);
  auto map = vantage::map::OccupancyMap::from_snapshot(bytes);
  if (map) (void)map->count(vantage::map::Occupancy::kOccupied);
  vantage::map::GridSpec spec;
  spec.dims = {16, 16, 16};
  vantage::map::MapReplica replica(spec, 4);
  (void)replica.on_snapshot(bytes);
  return 0;
}
