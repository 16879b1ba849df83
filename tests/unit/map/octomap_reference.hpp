#pragma once
// The per-voxel OctoMap writer write_octomap() used before the top-down build (one setNodeValue
// per known voxel, then the same prune/write): the reference its files must equal byte for byte.

#include <octomap/OcTree.h>

#include <cmath>
#include <filesystem>
#include <limits>
#include <string>

#include "vantage/map/occupancy_map.hpp"
#include "vantage/map/probabilistic_map.hpp"

namespace vantage::map::test {

template <typename LogOddsOf>
bool reference_write_tree(const GridSpec& g, const LogOddsSettings& s, const std::filesystem::path& file, LogOddsOf&& log_odds_of) {
  Eigen::Vector3i off;
  for (int a = 0; a < 3; ++a) off[a] = static_cast<int>(std::lround(g.origin_m[a] / g.voxel_m));
  octomap::OcTree tree(g.voxel_m);
  tree.setProbHit(s.prob_hit);
  tree.setProbMiss(s.prob_miss);
  tree.setClampingThresMin(s.clamp_min_prob);
  tree.setClampingThresMax(s.clamp_max_prob);
  tree.setOccupancyThres(s.occupied_prob);
  for (int z = 0; z < g.dims.z(); ++z)
    for (int y = 0; y < g.dims.y(); ++y)
      for (int x = 0; x < g.dims.x(); ++x) {
        const float l = log_odds_of(g.index({x, y, z}));
        if (std::isnan(l)) continue;
        const octomap::OcTreeKey key(static_cast<octomap::key_type>(32768 + off[0] + x), static_cast<octomap::key_type>(32768 + off[1] + y),
                                     static_cast<octomap::key_type>(32768 + off[2] + z));
        tree.setNodeValue(key, l, true);
      }
  tree.updateInnerOccupancy();
  if (file.extension() == ".bt") return tree.writeBinary(file.string());
  tree.prune();
  return tree.write(file.string());
}

inline bool reference_write_octomap(const OccupancyMap& map, const std::filesystem::path& file) {
  const LogOddsSettings s;
  const float lo = static_cast<float>(std::log(s.clamp_min_prob / (1 - s.clamp_min_prob)));
  const float hi = static_cast<float>(std::log(s.clamp_max_prob / (1 - s.clamp_max_prob)));
  return reference_write_tree(map.spec(), s, file, [&](std::uint32_t i) {
    switch (map.at_index(i)) {
      case Occupancy::kFree: return lo;
      case Occupancy::kOccupied: return hi;
      case Occupancy::kUnknown: break;
    }
    return std::numeric_limits<float>::quiet_NaN();
  });
}

inline bool reference_write_octomap(const ProbabilisticMap& map, const std::filesystem::path& file) {
  return reference_write_tree(map.spec(), map.settings(), file, [&](std::uint32_t i) {
    const std::int8_t q = map.log_odds_at(i);
    if (q == ProbabilisticMap::kUnknownLogOdds) return std::numeric_limits<float>::quiet_NaN();
    return static_cast<float>(q / ProbabilisticMap::kLogOddsScale);
  });
}

}  // namespace vantage::map::test
