#include "vantage/map/map_replica.hpp"

#include <algorithm>

namespace vantage::map {

MapReplica::MapReplica(const GridSpec& spec, std::size_t max_held) : map_(spec), max_held_(std::max<std::size_t>(1, max_held)) {}

Expected<MapReplica::Outcome> MapReplica::on_delta(std::span<const std::uint8_t> encoded) {
  const auto header = peek_delta_header(encoded);
  if (!header) return std::unexpected(header.error());
  if (header->new_version <= map_.version() && !needs_snapshot_) return Outcome::kStale;
  auto delta = decode(encoded, map_.spec().voxel_count());
  if (!delta) return std::unexpected(delta.error());
  return on_delta(std::move(*delta));
}

Expected<MapReplica::Outcome> MapReplica::on_delta(MapDelta delta) {
  if (delta.new_version <= delta.base_version)
    return fail(ErrorCode::kInvalidArgument, "map delta: new version not after base version");
  if (!needs_snapshot_ && delta.new_version <= map_.version()) return Outcome::kStale;
  if (!needs_snapshot_ && delta.base_version == map_.version()) {
    if (auto ok = map_.apply(delta); !ok) return std::unexpected(ok.error());
    return Outcome::kApplied;
  }
  // A gap (or still waiting for the snapshot): hold it for catching up after the snapshot.
  if (!needs_snapshot_) ++gaps_;
  needs_snapshot_ = true;
  held_.push_back(std::move(delta));
  while (held_.size() > max_held_) held_.pop_front();
  return Outcome::kHeld;
}

Expected<MapReplica::Outcome> MapReplica::on_snapshot(std::span<const std::uint8_t> encoded) {
  auto m = OccupancyMap::from_snapshot(encoded);
  if (!m) return std::unexpected(m.error());
  if (!needs_snapshot_ && m->version() <= map_.version() && m->spec() == map_.spec()) return Outcome::kStale;
  map_ = std::move(*m);
  needs_snapshot_ = false;
  drain_held();
  return Outcome::kLoaded;
}

void MapReplica::drain_held() {
  std::sort(held_.begin(), held_.end(), [](const MapDelta& a, const MapDelta& b) { return a.base_version < b.base_version; });
  while (!held_.empty()) {
    MapDelta& d = held_.front();
    if (d.new_version <= map_.version()) {
      held_.pop_front();
      continue;
    }
    if (d.base_version != map_.version()) {
      // Still a hole between the snapshot and the held deltas: wait for a newer snapshot.
      needs_snapshot_ = true;
      return;
    }
    if (!map_.apply(d)) {
      needs_snapshot_ = true;
      return;
    }
    held_.pop_front();
  }
}

}  // namespace vantage::map
