#include "convert.hpp"

#include "vantage/dds/convert.hpp"

namespace vantage::mapping::node {

msg::GridSpec to_msg(const map::GridSpec& grid) {
  msg::GridSpec m;
  m.origin_m().x(grid.origin_m.x());
  m.origin_m().y(grid.origin_m.y());
  m.origin_m().z(grid.origin_m.z());
  m.voxel_m(grid.voxel_m);
  m.dims({static_cast<std::uint32_t>(grid.dims.x()), static_cast<std::uint32_t>(grid.dims.y()), static_cast<std::uint32_t>(grid.dims.z())});
  return m;
}

msg::MapDelta delta_msg(const msg::Header& header, std::uint64_t base_version, std::uint64_t new_version, const map::GridSpec& grid,
                        std::size_t change_count, std::span<const std::uint8_t> payload) {
  msg::MapDelta m;
  m.header(header);
  m.base_version(base_version);
  m.new_version(new_version);
  m.grid(to_msg(grid));
  m.encoding(msg::kMapEncodingVmd1);
  m.change_count(static_cast<std::uint32_t>(change_count));
  m.payload().assign(payload.begin(), payload.end());
  return m;
}

msg::MapSnapshot snapshot_msg(const msg::Header& header, std::uint64_t version, const map::GridSpec& grid,
                              std::span<const std::uint8_t> payload) {
  msg::MapSnapshot m;
  m.header(header);
  m.version(version);
  m.grid(to_msg(grid));
  m.encoding(msg::kMapEncodingVmd1);
  m.change_count(0);
  m.payload().assign(payload.begin(), payload.end());
  return m;
}

Expected<Correction> correction_from_msg(const msg::RegisteredScan& m) {
  Correction c;
  c.sequence = m.header().scan_sequence();
  if (m.status() != msg::kRegistrationOk) return c;  // measured pose kept
  auto pose = dds::to_pose(m.T_world_sensor());
  if (!pose) return std::unexpected(pose.error());
  c.pose = *pose;
  return c;
}

}  // namespace vantage::mapping::node
