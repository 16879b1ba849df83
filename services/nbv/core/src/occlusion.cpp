#include "vantage/nbv/occlusion.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "vantage/map/occupancy_map.hpp"

namespace vantage::nbv {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

bool blocking_state(std::uint8_t s, bool unknown_blocks) {
  if (s == static_cast<std::uint8_t>(map::Occupancy::kOccupied)) return true;
  if (s == static_cast<std::uint8_t>(map::Occupancy::kFree)) return false;
  return unknown_blocks;  // unknown (or an invalid value, treated as unknown)
}

/// Clips the segment p0 + t d, t in [0, 1], to the box [0, dims] (voxel units).
/// Returns false when it misses the box; t0/t1 get the part inside.
bool clip(const Eigen::Vector3d& p0, const Eigen::Vector3d& d, const Eigen::Vector3i& dims, double& t0, double& t1) {
  t0 = 0.0;
  t1 = 1.0;
  for (int a = 0; a < 3; ++a) {
    const double lo = 0.0, hi = dims[a];
    if (d[a] == 0.0) {
      if (p0[a] < lo || p0[a] > hi) return false;
      continue;
    }
    double ta = (lo - p0[a]) / d[a], tb = (hi - p0[a]) / d[a];
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
    if (t0 > t1) return false;
  }
  return true;
}

/// Amanatides-Woo walk of the cells [lo, hi] that p0 + t d passes through for t in [t0, t1]
/// (cells of unit size in the units of p0 and d). visit(cell, t_in, t_out) returns true to stop;
/// the walk returns whether it was stopped.
template <typename Visit>
bool walk(const Eigen::Vector3d& p0, const Eigen::Vector3d& d, double t0, double t1, const Eigen::Vector3i& lo,
          const Eigen::Vector3i& hi, Visit&& visit) {
  int c[3], step[3];
  double tmax[3], tdelta[3];
  for (int a = 0; a < 3; ++a) {
    const double s = p0[a] + d[a] * t0;
    c[a] = std::clamp(static_cast<int>(std::floor(s)), lo[a], hi[a]);
    if (d[a] > 0.0) {
      step[a] = 1;
      tmax[a] = (c[a] + 1 - p0[a]) / d[a];
      tdelta[a] = 1.0 / d[a];
    } else if (d[a] < 0.0) {
      step[a] = -1;
      tmax[a] = (c[a] - p0[a]) / d[a];
      tdelta[a] = -1.0 / d[a];
    } else {
      step[a] = 0;
      tmax[a] = kInf;
      tdelta[a] = kInf;
    }
  }
  double t_in = t0;
  for (;;) {
    const int a = tmax[0] < tmax[1] ? (tmax[0] < tmax[2] ? 0 : 2) : (tmax[1] < tmax[2] ? 1 : 2);
    const double t_out = std::min(tmax[a], t1);
    if (visit(c, t_in, t_out)) return true;
    if (tmax[a] >= t1) return false;
    c[a] += step[a];
    if (c[a] < lo[a] || c[a] > hi[a]) return false;
    t_in = tmax[a];
    tmax[a] += tdelta[a];
  }
}

}  // namespace

namespace {
// Chessboard (max-norm) distance in bricks to the nearest flagged brick, by a forward and a
// backward chamfer pass over the 26-neighbourhood (exact for this metric), capped at 255.
std::vector<std::uint8_t> brick_distances(const std::vector<std::uint8_t>& flag, const Eigen::Vector3i& n) {
  std::vector<std::uint8_t> d(flag.size());
  for (std::size_t i = 0; i < flag.size(); ++i) d[i] = flag[i] ? 0 : 255;
  auto idx = [&](int x, int y, int z) {
    return static_cast<std::size_t>(x) + static_cast<std::size_t>(n.x()) * (static_cast<std::size_t>(y) + static_cast<std::size_t>(n.y()) * static_cast<std::size_t>(z));
  };
  auto pass = [&](int dir) {
    const int x0 = dir > 0 ? 0 : n.x() - 1, y0 = dir > 0 ? 0 : n.y() - 1, z0 = dir > 0 ? 0 : n.z() - 1;
    for (int z = z0; z >= 0 && z < n.z(); z += dir)
      for (int y = y0; y >= 0 && y < n.y(); y += dir)
        for (int x = x0; x >= 0 && x < n.x(); x += dir) {
          std::uint8_t best = d[idx(x, y, z)];
          if (best == 0) continue;
          for (int dz = -1; dz <= 1; ++dz)
            for (int dy = -1; dy <= 1; ++dy)
              for (int dx = -1; dx <= 1; ++dx) {
                const int xx = x + dx, yy = y + dy, zz = z + dz;
                if (xx < 0 || yy < 0 || zz < 0 || xx >= n.x() || yy >= n.y() || zz >= n.z()) continue;
                const std::uint8_t v = d[idx(xx, yy, zz)];
                if (v < 255 && v + 1 < best) best = static_cast<std::uint8_t>(v + 1);
              }
          d[idx(x, y, z)] = best;
        }
  };
  pass(1);
  pass(-1);
  return d;
}
}  // namespace

OcclusionGrid::OcclusionGrid(const map::GridSpec& spec, std::span<const std::uint8_t> states, bool unknown_blocks)
    : spec_(spec), unknown_blocks_(unknown_blocks) {
  if (!spec.valid() || states.size() != spec.voxel_count()) return;  // empty grid: blocked() = unknown_blocks
  nb_ = (spec.dims.array() + (kBrick - 1)) / kBrick;
  const std::size_t bricks = static_cast<std::size_t>(nb_.x()) * nb_.y() * nb_.z();
  brick_flag_.assign(bricks, 0);
  bits_.assign(bricks * 8, 0);
  std::size_t index = 0;
  for (int z = 0; z < spec.dims.z(); ++z) {
    for (int y = 0; y < spec.dims.y(); ++y) {
      const std::size_t brick_row = static_cast<std::size_t>(nb_.x()) * ((y >> 3) + static_cast<std::size_t>(nb_.y()) * (z >> 3));
      const unsigned word_in_brick = static_cast<unsigned>(z & 7);
      const unsigned bit_row = static_cast<unsigned>(y & 7) << 3;
      for (int x = 0; x < spec.dims.x(); ++x, ++index) {
        if (!blocking_state(states[index], unknown_blocks)) continue;
        const std::size_t brick = brick_row + static_cast<std::size_t>(x >> 3);
        bits_[brick * 8 + word_in_brick] |= std::uint64_t{1} << (bit_row | static_cast<unsigned>(x & 7));
        brick_flag_[brick] = 1;
        ++blocking_voxels_;
      }
    }
  }
  brick_dist_ = brick_distances(brick_flag_, nb_);
}

OcclusionGrid OcclusionGrid::from_map(const map::OccupancyMap& map, bool unknown_blocks) {
  return OcclusionGrid(map.spec(), map.states(), unknown_blocks);
}

bool OcclusionGrid::blocking(int x, int y, int z) const {
  const std::size_t brick = static_cast<std::size_t>(x >> 3) +
                            static_cast<std::size_t>(nb_.x()) * (static_cast<std::size_t>(y >> 3) +
                                                                 static_cast<std::size_t>(nb_.y()) * static_cast<std::size_t>(z >> 3));
  const std::uint64_t word = bits_[brick * 8 + static_cast<std::size_t>(z & 7)];
  return (word >> ((static_cast<unsigned>(y & 7) << 3) | static_cast<unsigned>(x & 7))) & 1U;
}

bool OcclusionGrid::walk_brick(const Eigen::Vector3d& p0, const Eigen::Vector3d& d, const Eigen::Vector3d& inv,
                               double t0, double t1, const Eigen::Vector3i& brick, std::size_t brick_index) const {
  // Amanatides-Woo over the (at most) 8^3 voxels of one brick, reading the brick's 8 words (one
  // cache line) directly: word z, bit (y * 8 + x) in brick-local coordinates.
  const std::uint64_t* w = bits_.data() + brick_index * 8;
  int lo[3], hi[3], c[3], step[3];
  double tmax[3], tdelta[3];
  for (int a = 0; a < 3; ++a) {
    lo[a] = brick[a] * kBrick;
    hi[a] = std::min(lo[a] + kBrick - 1, spec_.dims[a] - 1);
    c[a] = std::clamp(static_cast<int>(std::floor(p0[a] + d[a] * t0)), lo[a], hi[a]);
    if (d[a] > 0.0) {
      step[a] = 1;
      tmax[a] = (c[a] + 1 - p0[a]) * inv[a];
      tdelta[a] = inv[a];
    } else if (d[a] < 0.0) {
      step[a] = -1;
      tmax[a] = (c[a] - p0[a]) * inv[a];
      tdelta[a] = -inv[a];
    } else {
      step[a] = 0;
      tmax[a] = kInf;
      tdelta[a] = kInf;
    }
  }
  for (;;) {
    if ((w[c[2] - lo[2]] >> ((static_cast<unsigned>(c[1] - lo[1]) << 3) | static_cast<unsigned>(c[0] - lo[0]))) & 1U)
      return true;
    const int a = tmax[0] < tmax[1] ? (tmax[0] < tmax[2] ? 0 : 2) : (tmax[1] < tmax[2] ? 1 : 2);
    if (tmax[a] >= t1) return false;
    c[a] += step[a];
    if (c[a] < lo[a] || c[a] > hi[a]) return false;
    tmax[a] += tdelta[a];
  }
}

bool OcclusionGrid::blocked(const Eigen::Vector3d& a_world, const Eigen::Vector3d& b_world) const {
  if (brick_flag_.empty()) return unknown_blocks_;
  const Eigen::Vector3d p0 = (a_world - spec_.origin_m) / spec_.voxel_m;
  const Eigen::Vector3d d = (b_world - a_world) / spec_.voxel_m;
  double t0 = 0.0, t1 = 1.0;
  if (!clip(p0, d, spec_.dims, t0, t1)) return unknown_blocks_;
  if (unknown_blocks_ && (t0 > 0.0 || t1 < 1.0)) return true;  // leaves the grid: unknown there
  // March over bricks: in a flagged brick walk its voxels; in an empty brick at chessboard distance
  // k from the nearest flagged one, every point within (k - 1) bricks (max-norm) is empty, so skip
  // that far along the ray at once (or to the brick's exit when k = 1).
  const double dmax = std::max({std::fabs(d.x()), std::fabs(d.y()), std::fabs(d.z())});
  if (dmax == 0.0) {
    const Eigen::Vector3i k = p0.array().floor().cast<int>().min(spec_.dims.array() - 1).max(0);
    return blocking(k.x(), k.y(), k.z());
  }
  const Eigen::Vector3i hi_b = nb_ - Eigen::Vector3i::Ones();
  Eigen::Vector3d inv;
  for (int a = 0; a < 3; ++a) inv[a] = d[a] != 0.0 ? 1.0 / d[a] : kInf;
  const double skip_per_brick = kBrick / dmax;
  auto brick_at = [&](double t) {
    const Eigen::Vector3d p = p0 + d * t;
    Eigen::Vector3i b;
    for (int a = 0; a < 3; ++a) b[a] = std::clamp(static_cast<int>(std::floor(p[a] * (1.0 / kBrick))), 0, hi_b[a]);
    return b;
  };
  double t = t0;
  Eigen::Vector3i b = brick_at(t);
  for (;;) {
    const std::size_t bi = static_cast<std::size_t>(b.x()) +
                           static_cast<std::size_t>(nb_.x()) * (static_cast<std::size_t>(b.y()) + static_cast<std::size_t>(nb_.y()) * static_cast<std::size_t>(b.z()));
    const int k = brick_dist_[bi];
    // parametric exit of brick b, and the axis it leaves by (bricks are stepped, not re-derived
    // from the point, so that a ray nearly parallel to a face always makes progress)
    double t_exit = kInf;
    int exit_axis = 0;
    for (int a = 0; a < 3; ++a) {
      double te = kInf;
      if (d[a] > 0.0) te = ((b[a] + 1) * kBrick - p0[a]) * inv[a];
      else if (d[a] < 0.0) te = (b[a] * kBrick - p0[a]) * inv[a];
      if (te < t_exit) {
        t_exit = te;
        exit_axis = a;
      }
    }
    t_exit = std::max(t_exit, t);
    if (k == 0) {
      if (walk_brick(p0, d, inv, t, std::min(t_exit, t1), b, bi)) return true;
    } else if (k > 1) {
      const double t_jump = t + (k - 1) * skip_per_brick;
      if (t_jump > t_exit) {
        if (t_jump >= t1) return false;
        t = t_jump;
        b = brick_at(t);
        continue;
      }
    }
    if (t_exit >= t1) return false;
    t = t_exit;
    b[exit_axis] += d[exit_axis] > 0.0 ? 1 : -1;
    if (b[exit_axis] < 0 || b[exit_axis] > hi_b[exit_axis]) return false;
  }
}

bool ReferenceOcclusion::blocked(const Eigen::Vector3d& a_world, const Eigen::Vector3d& b_world) const {
  if (!spec_.valid() || states_.size() != spec_.voxel_count()) return unknown_blocks_;
  const Eigen::Vector3d p0 = (a_world - spec_.origin_m) / spec_.voxel_m;
  const Eigen::Vector3d d = (b_world - a_world) / spec_.voxel_m;
  double t0 = 0.0, t1 = 1.0;
  if (!clip(p0, d, spec_.dims, t0, t1)) return unknown_blocks_;
  if (unknown_blocks_ && (t0 > 0.0 || t1 < 1.0)) return true;
  return walk(p0, d, t0, t1, Eigen::Vector3i::Zero(), spec_.dims - Eigen::Vector3i::Ones(),
              [&](const int* c, double, double) {
                return blocking_state(states_[spec_.index(Eigen::Vector3i(c[0], c[1], c[2]))], unknown_blocks_);
              });
}

}  // namespace vantage::nbv
