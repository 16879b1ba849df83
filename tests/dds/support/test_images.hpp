#pragma once
// Deterministic range images for the DDS tests: every REP 117 special value, with NaN payloads
// and signs, so a bit-for-bit comparison catches any conversion on the way.

#include <bit>
#include <cstdint>
#include <random>
#include <vector>

#include <vantage/msg/sensor.h>

#include "vantage/dds/convert.hpp"

namespace vantage::dds::testing {

inline std::vector<float> pattern_ranges(std::uint32_t seed, std::size_t count) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> range(0.06f, 3.0f);
  std::vector<float> r(count);
  for (std::size_t i = 0; i < count; ++i) {
    const auto low = static_cast<std::uint32_t>((i * 2654435761u + seed) & 0x3fffffu);
    switch (i % 8) {
      case 0: r[i] = std::bit_cast<float>(0x7fc00000u | low); break;          // quiet NaN, payload
      case 1: r[i] = std::bit_cast<float>(0xffc00000u | low); break;          // negative quiet NaN
      case 2: r[i] = std::bit_cast<float>(0x7f800000u | (low | 1u)); break;   // signalling NaN
      case 3: r[i] = std::bit_cast<float>(0x7f800000u); break;                // +Inf: no return
      case 4: r[i] = std::bit_cast<float>(0xff800000u); break;                // -Inf: too close
      case 5: r[i] = (i % 16 == 5) ? -0.0f : std::bit_cast<float>(low | 1u); break;  // -0, denormal
      default: r[i] = range(rng); break;
    }
  }
  return r;
}

/// A full image whose values come from pattern_ranges(seed, width*height).
inline msg::RangeImage pattern_image(std::uint32_t seed, std::uint64_t sequence, std::uint32_t width = 256,
                                     std::uint32_t height = 256) {
  msg::RangeImage m;
  m.header(make_header("test-run", sequence, "sensor"));
  m.request_id(sequence);
  m.width(width);
  m.height(height);
  m.angular_model(msg::kEquidistantCone);
  m.fov_rad(0.7853981633974483);
  m.min_range_m(0.06);
  m.max_range_m(3.0);
  m.ranges_m(pattern_ranges(seed, std::size_t{width} * height));
  geometry::Pose pose = geometry::from_xyz_rpy({0.3, -0.2, 0.9}, {0.1, -0.4, 2.0});
  m.T_world_sensor(to_msg(pose));
  m.joints_rad({0.1, -0.2, 0.3, -0.4, 0.5, -0.6});
  return m;
}

/// Index of the first value whose bits differ, or -1 when all are identical.
inline long first_bit_difference(const std::vector<float>& a, const std::vector<float>& b) {
  if (a.size() != b.size()) return 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (std::bit_cast<std::uint32_t>(a[i]) != std::bit_cast<std::uint32_t>(b[i])) return static_cast<long>(i);
  }
  return -1;
}

}  // namespace vantage::dds::testing
