#pragma once
// The only place where mapping's core types meet the generated message types.

#include <cstdint>
#include <optional>
#include <span>
#include <string_view>

#include <vantage/msg/map.h>
#include <vantage/msg/model.h>

#include "vantage/core/error.hpp"
#include "vantage/geometry/geometry.hpp"
#include "vantage/map/grid.hpp"

namespace vantage::mapping::node {

msg::GridSpec to_msg(const map::GridSpec& grid);

msg::MapDelta delta_msg(const msg::Header& header, std::uint64_t base_version, std::uint64_t new_version, const map::GridSpec& grid,
                        std::size_t change_count, std::span<const std::uint8_t> payload);
msg::MapSnapshot snapshot_msg(const msg::Header& header, std::uint64_t version, const map::GridSpec& grid,
                              std::span<const std::uint8_t> payload);

/// A registration result for the pose synchroniser: the sequence it is for and the corrected pose
/// (nullopt when registration kept the measured pose or failed).
struct Correction {
  std::uint64_t sequence = 0;
  std::optional<geometry::Pose> pose;
};
Expected<Correction> correction_from_msg(const msg::RegisteredScan& message);

}  // namespace vantage::mapping::node
