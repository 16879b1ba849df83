#pragma once
// Amanatides-Woo voxel traversal in grid coordinates (1 unit = 1 voxel, grid corner at 0) and
// segment clipping to the grid box. Shared by the queries, the integrator and the exact reference.

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstdint>
#include <limits>

#include <Eigen/Core>

namespace vantage::map::detail {

/// Clips g0 -> g1 to [0, dims] (shrunk by a hair so floor() stays inside). Returns false when the
/// segment misses the box; otherwise t0 <= t1 in [0, 1] along the segment.
inline bool clip_to_grid(const Eigen::Vector3d& g0, const Eigen::Vector3d& g1, const Eigen::Vector3i& dims,
                         double& t0, double& t1) {
  constexpr double kEps = 1e-9;
  t0 = 0.0;
  t1 = 1.0;
  for (int a = 0; a < 3; ++a) {
    const double lo = kEps, hi = dims[a] - 1e-7;
    const double d = g1[a] - g0[a];
    if (std::abs(d) < 1e-300) {
      if (g0[a] < lo || g0[a] > hi) return false;
      continue;
    }
    double ta = (lo - g0[a]) / d, tb = (hi - g0[a]) / d;
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
    if (t0 > t1) return false;
  }
  return true;
}

inline bool inside_grid(const Eigen::Vector3d& g, const Eigen::Vector3i& dims) {
  return g.x() >= 0 && g.y() >= 0 && g.z() >= 0 && g.x() < dims.x() && g.y() < dims.y() && g.z() < dims.z();
}

/// Visits the voxels from the one containing g0 to the one containing g1 (both inside the grid),
/// calling visit(x, y, z) -> bool (false stops). Returns the number of voxels visited.
template <typename Visit>
inline std::size_t traverse(const Eigen::Vector3d& g0, const Eigen::Vector3d& g1, const Eigen::Vector3i& dims,
                            Visit&& visit) {
  int key[3], end[3], step[3];
  double t_max[3], t_delta[3];
  int n = 0;
  for (int a = 0; a < 3; ++a) {
    key[a] = std::clamp(static_cast<int>(std::floor(g0[a])), 0, dims[a] - 1);
    end[a] = std::clamp(static_cast<int>(std::floor(g1[a])), 0, dims[a] - 1);
    const double d = g1[a] - g0[a];
    n += std::abs(end[a] - key[a]);
    if (d > 0) {
      step[a] = 1;
      t_delta[a] = 1.0 / d;
      t_max[a] = (key[a] + 1 - g0[a]) / d;
    } else if (d < 0) {
      step[a] = -1;
      t_delta[a] = -1.0 / d;
      t_max[a] = (g0[a] - key[a]) / -d;
    } else {
      step[a] = 0;
      t_delta[a] = std::numeric_limits<double>::infinity();
      t_max[a] = std::numeric_limits<double>::infinity();
    }
  }
  std::size_t visited = 0;
  for (int i = 0;; ++i) {
    ++visited;
    if (!visit(key[0], key[1], key[2]) || i == n) break;
    // Step along the axis whose boundary comes first, never past the end voxel on that axis.
    int a = t_max[0] < t_max[1] ? (t_max[0] < t_max[2] ? 0 : 2) : (t_max[1] < t_max[2] ? 1 : 2);
    if (key[a] == end[a]) {
      // Float round-off: pick the first axis that still has steps left.
      a = key[0] != end[0] ? 0 : (key[1] != end[1] ? 1 : 2);
    }
    key[a] += step[a] != 0 ? step[a] : (end[a] > key[a] ? 1 : -1);
    t_max[a] += t_delta[a];
  }
  return visited;
}

}  // namespace vantage::map::detail

namespace vantage::map::detail {

/// As traverse(), but hands the visitor the linear index (x + nx*y + nx*ny*z); the visitor
/// returns false to stop. The integrator's inner loop: the crossing parameters are 2^-50
/// fixed-point integers held in registers and the axis is chosen without branches, so a step is a
/// handful of integer operations (the double version with indexed arrays spent ~20 cycles on the
/// loop-carried chain through memory).
template <typename Visit>
inline std::size_t traverse_index(const Eigen::Vector3d& g0, const Eigen::Vector3d& g1, const Eigen::Vector3i& dims,
                                  Visit&& visit) {
  constexpr double kOne = 1125899906842624.0;          // 2^50: t = 1 at the segment's end
  constexpr std::int64_t kFar = std::int64_t{1} << 61;  // "never" (no motion along the axis)
  const std::int64_t stride[3] = {1, dims.x(), static_cast<std::int64_t>(dims.x()) * dims.y()};
  std::int64_t t[3], dt[3], step[3];
  int left[3];
  std::int64_t index = 0;
  int n = 0;
  for (int a = 0; a < 3; ++a) {
    const int key = std::clamp(static_cast<int>(g0[a]), 0, dims[a] - 1);
    const int end = std::clamp(static_cast<int>(g1[a]), 0, dims[a] - 1);
    index += key * stride[a];
    left[a] = std::abs(end - key);
    n += left[a];
    const double d = g1[a] - g0[a];
    if (d != 0.0) {
      const double inv = 1.0 / std::abs(d);
      const double first = (d > 0 ? (key + 1 - g0[a]) : (g0[a] - key)) * inv;
      dt[a] = static_cast<std::int64_t>(std::min(inv * kOne, 0.25 * static_cast<double>(kFar)));
      t[a] = static_cast<std::int64_t>(std::min(first * kOne, 0.25 * static_cast<double>(kFar)));
      step[a] = d > 0 ? stride[a] : -stride[a];
    } else {
      dt[a] = 0;
      t[a] = kFar;
      step[a] = 0;
    }
  }
  std::int64_t tx = t[0], ty = t[1], tz = t[2];
  const std::int64_t dx = dt[0], dy = dt[1], dz = dt[2], sx = step[0], sy = step[1], sz = step[2];
  int lx = left[0], ly = left[1], lz = left[2];
  if (!visit(static_cast<std::uint32_t>(index))) return 1;
  for (int i = 0; i < n; ++i) {
    std::int64_t bx = (tx <= ty) & (tx <= tz);
    std::int64_t by = (1 - bx) & (ty <= tz);
    std::int64_t bz = 1 - bx - by;
    // Round-off may pick an axis that is already at its end voxel: take one with steps left.
    if ((bx & (lx == 0)) | (by & (ly == 0)) | (bz & (lz == 0))) [[unlikely]] {
      bx = lx > 0;
      by = !bx && ly > 0;
      bz = 1 - bx - by;
    }
    lx -= static_cast<int>(bx);
    ly -= static_cast<int>(by);
    lz -= static_cast<int>(bz);
    index += ((-bx) & sx) + ((-by) & sy) + ((-bz) & sz);
    tx += (-bx) & dx;
    ty += (-by) & dy;
    tz += (-bz) & dz;
    if (!visit(static_cast<std::uint32_t>(index))) return static_cast<std::size_t>(i) + 2;
  }
  return static_cast<std::size_t>(n) + 1;
}

}  // namespace vantage::map::detail

namespace vantage::map::detail {

/// As traverse_index() (the same voxels in the same order, the same round-off choices), but hands
/// the visitor a position built from per-axis offset tables, pos = ox[x] + oy[y] + oz[z]: the
/// brick-ordered bit position of BrickBits. The keys live in registers; a step adds one table
/// read per axis.
template <typename Visit>
inline std::size_t traverse_pos(const Eigen::Vector3d& g0, const Eigen::Vector3d& g1, const Eigen::Vector3i& dims,
                                const std::uint32_t* ox, const std::uint32_t* oy, const std::uint32_t* oz, Visit&& visit) {
  constexpr double kOne = 1125899906842624.0;          // 2^50: t = 1 at the segment's end
  constexpr std::int64_t kFar = std::int64_t{1} << 61;  // "never" (no motion along the axis)
  std::int64_t t[3], dt[3];
  int key[3], step[3], left[3];
  int n = 0;
  for (int a = 0; a < 3; ++a) {
    key[a] = std::clamp(static_cast<int>(g0[a]), 0, dims[a] - 1);
    const int end = std::clamp(static_cast<int>(g1[a]), 0, dims[a] - 1);
    left[a] = std::abs(end - key[a]);
    n += left[a];
    const double d = g1[a] - g0[a];
    if (d != 0.0) {
      const double inv = 1.0 / std::abs(d);
      const double first = (d > 0 ? (key[a] + 1 - g0[a]) : (g0[a] - key[a])) * inv;
      dt[a] = static_cast<std::int64_t>(std::min(inv * kOne, 0.25 * static_cast<double>(kFar)));
      t[a] = static_cast<std::int64_t>(std::min(first * kOne, 0.25 * static_cast<double>(kFar)));
      step[a] = d > 0 ? 1 : -1;
    } else {
      dt[a] = 0;
      t[a] = kFar;
      step[a] = 0;
    }
  }
  std::int64_t tx = t[0], ty = t[1], tz = t[2];
  const std::int64_t dx = dt[0], dy = dt[1], dz = dt[2];
  const int sx = step[0], sy = step[1], sz = step[2];
  int kx = key[0], ky = key[1], kz = key[2];
  int lx = left[0], ly = left[1], lz = left[2];
  std::uint32_t px = ox[kx], py = oy[ky], pz = oz[kz];
  if (!visit(px + py + pz)) return 1;
  for (int i = 0; i < n; ++i) {
    int bx = (tx <= ty) & (tx <= tz);
    int by = (1 - bx) & (ty <= tz);
    int bz = 1 - bx - by;
    // Round-off may pick an axis that is already at its end voxel: take one with steps left.
    if ((bx & (lx == 0)) | (by & (ly == 0)) | (bz & (lz == 0))) [[unlikely]] {
      bx = lx > 0;
      by = !bx && ly > 0;
      bz = 1 - bx - by;
    }
    lx -= bx;
    ly -= by;
    lz -= bz;
    tx += (-static_cast<std::int64_t>(bx)) & dx;
    ty += (-static_cast<std::int64_t>(by)) & dy;
    tz += (-static_cast<std::int64_t>(bz)) & dz;
    // Branch-free: the axis pattern of a ray is irregular, a branch on it mispredicts.
    kx += (-bx) & sx;
    ky += (-by) & sy;
    kz += (-bz) & sz;
    px = ox[kx];
    py = oy[ky];
    pz = oz[kz];
    if (!visit(px + py + pz)) return static_cast<std::size_t>(i) + 2;
  }
  return static_cast<std::size_t>(n) + 1;
}

}  // namespace vantage::map::detail

namespace vantage::map::detail {

/// Brick-ordered bit positions whose three keys sit in fixed bit fields (BrickBits with
/// power-of-two brick dims): a step increments or decrements one field in place,
/// ((pos | ~field) + 1) & field or (pos - 1) & field, with no table read and no key registers.
struct BitFields {
  const std::uint32_t* offset[3];  ///< field value of each key, per axis
  std::uint32_t mask[3];           ///< the bits of each axis' field
};

/// The voxels from the one containing g0 to the one containing g1 (both inside the grid), in
/// order, as brick-ordered bit positions; visit(pos) -> bool (false stops). The integrator's inner
/// loop: crossing parameters are 2^-50 fixed-point integers, the axis choice is branch-free with a
/// short dependency chain from one step to the next (two compares per axis, not a minimum and
/// then equalities), and the key fields are stepped in place in one position word. An axis walked
/// in the negative direction holds its field complemented (every step is an increment); `flip`
/// undoes it. The step count is the end voxel's key distance, as in traverse_index; the voxels are
/// the same except at a crossing within float round-off of the segment's end (the integrator clips
/// segments 1e-7 voxel inside the grid, far beyond that round-off, so a walk never leaves it).
/// The start of a traverse_fields walk: crossing parameters and steps, position and flip.
struct FieldWalk {
  std::int64_t t[3];   ///< next crossing per axis, 2^-50 fixed point (kFar: none)
  std::int64_t dt[3];  ///< crossing spacing per axis
  std::uint32_t pos;   ///< position with negative-direction fields complemented
  std::uint32_t flip;  ///< fields complemented in pos
  int n;               ///< steps after the first voxel
};

inline constexpr std::int64_t kFieldWalkFar = std::int64_t{1} << 61;  ///< "never" (no motion along the axis)

inline FieldWalk field_walk(const Eigen::Vector3d& g0, const Eigen::Vector3d& g1, const Eigen::Vector3i& dims, const BitFields& f) {
  constexpr double kOne = 1125899906842624.0;  // 2^50: t = 1 at the segment's end
  constexpr std::int64_t kFar = kFieldWalkFar;
  FieldWalk w{};
  for (int a = 0; a < 3; ++a) {
    const int key = std::clamp(static_cast<int>(g0[a]), 0, dims[a] - 1);
    const int end = std::clamp(static_cast<int>(g1[a]), 0, dims[a] - 1);
    w.n += std::abs(end - key);
    const std::uint32_t field = f.offset[a][key];
    const double d = g1[a] - g0[a];
    if (d != 0.0) {
      const double inv = 1.0 / std::abs(d);
      const double first = (d > 0 ? (key + 1 - g0[a]) : (g0[a] - key)) * inv;
      w.dt[a] = static_cast<std::int64_t>(std::min(inv * kOne, 0.25 * static_cast<double>(kFar)));
      w.t[a] = static_cast<std::int64_t>(std::min(first * kOne, 0.25 * static_cast<double>(kFar)));
    } else {
      w.dt[a] = 0;
      w.t[a] = kFar;
    }
    if (d < 0) {
      w.pos |= ~field & f.mask[a];
      w.flip |= f.mask[a];
    } else {
      w.pos |= field;
    }
  }
  return w;
}

template <typename Visit>
inline std::size_t traverse_fields(const Eigen::Vector3d& g0, const Eigen::Vector3d& g1, const Eigen::Vector3i& dims,
                                   const BitFields& f, Visit&& visit) {
  const FieldWalk w = field_walk(g0, g1, dims, f);
  std::int64_t tx = w.t[0], ty = w.t[1], tz = w.t[2];
  const std::int64_t dx = w.dt[0], dy = w.dt[1], dz = w.dt[2];
  const std::uint32_t mx = f.mask[0], my = f.mask[1], mz = f.mask[2], flip = w.flip;
  std::uint32_t pos = w.pos;
  const int n = w.n;
  if (!visit(pos ^ flip)) return 1;
  for (int i = 0; i < n; ++i) {
    // All-ones for the stepping axis (ties: x, then y, then z), as mask arithmetic so that the
    // compiler keeps it free of branches.
    const std::int64_t kx = -static_cast<std::int64_t>((tx <= ty) & (tx <= tz));
    const std::int64_t ky = -static_cast<std::int64_t>((ty < tx) & (ty <= tz));
    const std::int64_t kz = ~(kx | ky);
    tx += kx & dx;
    ty += ky & dy;
    tz += kz & dz;
    const std::uint32_t m = (mx & static_cast<std::uint32_t>(kx)) | (my & static_cast<std::uint32_t>(ky)) | (mz & static_cast<std::uint32_t>(kz));
    pos = (((pos | ~m) + 1) & m) | (pos & ~m);
    if (!visit(pos ^ flip)) return static_cast<std::size_t>(i) + 2;
  }
  return static_cast<std::size_t>(n) + 1;
}

}  // namespace vantage::map::detail
