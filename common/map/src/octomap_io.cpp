#include "vantage/map/octomap_io.hpp"

#include <octomap/OcTree.h>

#include <cmath>
#include <fmt/format.h>
#include <memory>

namespace vantage::map {
namespace {

constexpr int kTreeCentre = 32768;  // OctoMap's key of the voxel [0, res) on each axis

Expected<Eigen::Vector3i> lattice_offset(const GridSpec& g) {
  Eigen::Vector3i off;
  for (int a = 0; a < 3; ++a) {
    const double f = g.origin_m[a] / g.voxel_m;
    off[a] = static_cast<int>(std::lround(f));
    if (std::abs(f - off[a]) > 1e-6)
      return fail(ErrorCode::kInvalidArgument, fmt::format("octomap: grid origin {} m is not on the {} m voxel lattice", g.origin_m[a], g.voxel_m));
    if (off[a] + g.dims[a] >= kTreeCentre || off[a] <= -kTreeCentre) return fail(ErrorCode::kOutOfRange, "octomap: grid beyond the tree's key range");
  }
  return off;
}

enum class Format { kBinary, kFull };

Expected<Format> format_of(const std::filesystem::path& file) {
  const auto ext = file.extension().string();
  if (ext == ".bt") return Format::kBinary;
  if (ext == ".ot") return Format::kFull;
  return fail(ErrorCode::kInvalidArgument, fmt::format("octomap: {} is neither .bt nor .ot", file.string()));
}

/// Builds the tree from per-voxel log-odds (NaN = unknown, skipped) and writes it.
template <typename LogOddsOf>
Expected<void> write_tree(const GridSpec& g, const LogOddsSettings& s, const std::filesystem::path& file, LogOddsOf&& log_odds_of) {
  const auto fmt = format_of(file);
  if (!fmt) return std::unexpected(fmt.error());
  const auto off = lattice_offset(g);
  if (!off) return std::unexpected(off.error());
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
        const octomap::OcTreeKey key(static_cast<octomap::key_type>(kTreeCentre + (*off)[0] + x),
                                     static_cast<octomap::key_type>(kTreeCentre + (*off)[1] + y),
                                     static_cast<octomap::key_type>(kTreeCentre + (*off)[2] + z));
        tree.setNodeValue(key, l, true);
      }
  tree.updateInnerOccupancy();
  bool ok = false;
  if (*fmt == Format::kBinary) {
    ok = tree.writeBinary(file.string());  // maximum likelihood + prune
  } else {
    tree.prune();
    ok = tree.write(file.string());
  }
  if (!ok) return fail(ErrorCode::kIoError, fmt::format("octomap: cannot write {}", file.string()));
  return {};
}

}  // namespace

Expected<void> write_octomap(const OccupancyMap& map, const std::filesystem::path& file) {
  const LogOddsSettings s;
  const float lo = static_cast<float>(std::log(s.clamp_min_prob / (1 - s.clamp_min_prob)));
  const float hi = static_cast<float>(std::log(s.clamp_max_prob / (1 - s.clamp_max_prob)));
  return write_tree(map.spec(), s, file, [&](std::uint32_t i) {
    switch (map.at_index(i)) {
      case Occupancy::kFree: return lo;
      case Occupancy::kOccupied: return hi;
      case Occupancy::kUnknown: break;
    }
    return std::numeric_limits<float>::quiet_NaN();
  });
}

Expected<void> write_octomap(const ProbabilisticMap& map, const std::filesystem::path& file) {
  return write_tree(map.spec(), map.settings(), file, [&](std::uint32_t i) {
    const std::int8_t q = map.log_odds_at(i);
    if (q == ProbabilisticMap::kUnknownLogOdds) return std::numeric_limits<float>::quiet_NaN();
    return static_cast<float>(q / ProbabilisticMap::kLogOddsScale);
  });
}

Expected<ProbabilisticMap> read_octomap(const std::filesystem::path& file, const GridSpec& spec, const LogOddsSettings& settings) {
  const auto fmt = format_of(file);
  if (!fmt) return std::unexpected(fmt.error());
  if (!std::filesystem::exists(file)) return fail(ErrorCode::kNotFound, fmt::format("octomap: {} does not exist", file.string()));
  const auto off = lattice_offset(spec);
  if (!off) return std::unexpected(off.error());
  std::unique_ptr<octomap::OcTree> tree;
  if (*fmt == Format::kBinary) {
    tree = std::make_unique<octomap::OcTree>(spec.voxel_m);
    if (!tree->readBinary(file.string())) return fail(ErrorCode::kIoError, fmt::format("octomap: cannot read {}", file.string()));
  } else {
    std::unique_ptr<octomap::AbstractOcTree> any(octomap::AbstractOcTree::read(file.string()));
    auto* t = dynamic_cast<octomap::OcTree*>(any.get());
    if (!t) return fail(ErrorCode::kIoError, fmt::format("octomap: {} is not a readable OcTree", file.string()));
    any.release();
    tree.reset(t);
  }
  if (std::abs(tree->getResolution() - spec.voxel_m) > 1e-9)
    return fail(ErrorCode::kInvalidArgument, fmt::format("octomap: {} has resolution {} m, the grid {} m", file.string(), tree->getResolution(), spec.voxel_m));

  ProbabilisticMap map(spec, settings);
  const double res = spec.voxel_m;
  for (auto it = tree->begin_leafs(), end = tree->end_leafs(); it != end; ++it) {
    const bool occupied = tree->isNodeOccupied(*it);
    int q = static_cast<int>(std::lround(it->getLogOdds() * ProbabilisticMap::kLogOddsScale));
    q = std::clamp(q, static_cast<int>(map.clamp_min_q()), static_cast<int>(map.clamp_max_q()));
    // Keep OctoMap's own occupied/free decision exactly, whatever the rounding.
    if (occupied && map.state_of(static_cast<std::int8_t>(q)) != Occupancy::kOccupied) q = 0;
    if (!occupied && map.state_of(static_cast<std::int8_t>(q)) != Occupancy::kFree) q = -1;
    const octomap::point3d c = it.getCoordinate();
    const double size = it.getSize();
    const int n = std::max(1, static_cast<int>(std::lround(size / res)));
    Eigen::Vector3i lo;
    for (int a = 0; a < 3; ++a) lo[a] = static_cast<int>(std::lround((c(static_cast<unsigned>(a)) - size / 2) / res)) - (*off)[a];
    for (int z = std::max(0, lo.z()); z < std::min(spec.dims.z(), lo.z() + n); ++z)
      for (int y = std::max(0, lo.y()); y < std::min(spec.dims.y(), lo.y() + n); ++y)
        for (int x = std::max(0, lo.x()); x < std::min(spec.dims.x(), lo.x() + n); ++x)
          map.set_log_odds(spec.index({x, y, z}), static_cast<std::int8_t>(q));
  }
  return map;
}

}  // namespace vantage::map
