#include "vantage/map/occupancy_map.hpp"

#include <zstd.h>

#include <algorithm>
#include <bit>
#include <cstring>
#include <fmt/format.h>

#include "dda.hpp"
#include "varint.hpp"
#include "zstd_bounded.hpp"

namespace vantage::map {
namespace {

constexpr std::uint8_t kUnknownByte = static_cast<std::uint8_t>(Occupancy::kUnknown);
constexpr std::uint8_t kFreeByte = static_cast<std::uint8_t>(Occupancy::kFree);
constexpr std::uint8_t kOccupiedByte = static_cast<std::uint8_t>(Occupancy::kOccupied);

}  // namespace

OccupancyMap::OccupancyMap(const GridSpec& spec) : spec_(spec) {
  if (!spec_.valid()) throw ConfigError(fmt::format("map grid: invalid spec (voxel {} m, dims {} {} {})",
                                                    spec_.voxel_m, spec_.dims.x(), spec_.dims.y(), spec_.dims.z()));
  state_.assign(spec_.voxel_count(), kUnknownByte);
  brick_dims_ = (spec_.dims.array() + (kBrick - 1)) / kBrick;
  const auto nx = static_cast<std::uint32_t>(spec_.dims.x()), nxy = nx * static_cast<std::uint32_t>(spec_.dims.y());
  if (std::has_single_bit(nx) && std::has_single_bit(nxy)) {
    shift_x_ = std::countr_zero(nx);
    shift_xy_ = std::countr_zero(nxy);
  }
  bricks_.resize(static_cast<std::size_t>(brick_dims_.prod()));
  rebuild_summary();
}

std::uint32_t OccupancyMap::brick_of(const Eigen::Vector3i& key) const {
  return static_cast<std::uint32_t>((key.x() / kBrick) + brick_dims_.x() * ((key.y() / kBrick) + brick_dims_.y() * (key.z() / kBrick)));
}

void OccupancyMap::rebuild_summary() {
  std::fill(bricks_.begin(), bricks_.end(), BrickCounts{});
  for (int z = 0; z < spec_.dims.z(); ++z)
    for (int y = 0; y < spec_.dims.y(); ++y) {
      const std::size_t row = spec_.index({0, y, z});
      const std::size_t brow = static_cast<std::size_t>(brick_dims_.x()) *
                               (static_cast<std::size_t>(y / kBrick) + static_cast<std::size_t>(brick_dims_.y()) * static_cast<std::size_t>(z / kBrick));
      for (int x = 0; x < spec_.dims.x(); ++x) {
        const std::uint8_t s = state_[row + static_cast<std::size_t>(x)];
        BrickCounts& b = bricks_[brow + static_cast<std::size_t>(x / kBrick)];
        b.occupied += s == kOccupiedByte;
        b.unknown += s == kUnknownByte;
      }
    }
}

std::uint32_t OccupancyMap::brick_of_index(std::uint32_t index) const {
  if (shift_x_ < 0) return brick_of(spec_.key(index));
  const std::uint32_t x = index & ((1u << shift_x_) - 1);
  const std::uint32_t y = (index >> shift_x_) & ((1u << (shift_xy_ - shift_x_)) - 1);
  const std::uint32_t z = index >> shift_xy_;
  return (x / kBrick) + static_cast<std::uint32_t>(brick_dims_.x()) *
                            ((y / kBrick) + static_cast<std::uint32_t>(brick_dims_.y()) * (z / kBrick));
}

void OccupancyMap::set_state(std::uint32_t index, Occupancy state) {
  const auto s = static_cast<std::uint8_t>(state);
  const std::uint8_t old = state_[index];
  if (old == s) return;
  state_[index] = s;
  BrickCounts& b = bricks_[brick_of_index(index)];
  if (old == kOccupiedByte) --b.occupied;
  if (old == kUnknownByte) --b.unknown;
  if (s == kOccupiedByte) ++b.occupied;
  if (s == kUnknownByte) ++b.unknown;
}

bool OccupancyMap::summary_consistent() const {
  OccupancyMap copy(*this);
  copy.rebuild_summary();
  for (std::size_t b = 0; b < bricks_.size(); ++b)
    if (copy.bricks_[b].occupied != bricks_[b].occupied || copy.bricks_[b].unknown != bricks_[b].unknown) return false;
  return true;
}

namespace {

/// Bit k of the result: byte k of v (memory order on little-endian hosts) equals b.
std::uint32_t bytes_equal(std::uint64_t v, std::uint8_t b) {
  constexpr std::uint64_t k7f = 0x7F7F7F7F7F7F7F7Full;
  const std::uint64_t x = v ^ (0x0101010101010101ull * b);      // zero bytes where equal
  const std::uint64_t zero = ~(((x & k7f) + k7f) | x | k7f);   // 0x80 in the zero bytes, exact
  return static_cast<std::uint32_t>(((zero >> 7) * 0x0102040810204080ull) >> 56);
}

/// 0xFF in byte k where bit k is set.
std::uint64_t byte_mask(std::uint32_t bits) {
  const std::uint64_t spread = ((bits & 0xFFu) * 0x0101010101010101ull) & 0x8040201008040201ull;  // bit k of byte k
  const std::uint64_t set = ((spread + 0x7F7F7F7F7F7F7F7Full) | spread) & 0x8080808080808080ull;  // 0x80 where nonzero
  return (set >> 7) * 0xFF;
}

int bit_count8(std::uint32_t v) {
  v = v - ((v >> 1) & 0x55u);
  v = (v & 0x33u) + ((v >> 2) & 0x33u);
  return static_cast<int>((v + (v >> 4)) & 0x0Fu);
}

}  // namespace

void OccupancyMap::set_row_states(std::uint32_t index, std::uint32_t brick, std::uint64_t states, std::uint32_t select) {
  std::uint64_t old;
  std::memcpy(&old, state_.data() + index, 8);
  const std::uint64_t m = byte_mask(select);
  const std::uint64_t now = (old & ~m) | (states & m);
  std::memcpy(state_.data() + index, &now, 8);
  const int d_occ = bit_count8(bytes_equal(now, kOccupiedByte)) - bit_count8(bytes_equal(old, kOccupiedByte));
  const int d_unk = bit_count8(bytes_equal(now, kUnknownByte)) - bit_count8(bytes_equal(old, kUnknownByte));
  BrickCounts& b = bricks_[brick];
  b.occupied = static_cast<std::uint16_t>(b.occupied + d_occ);
  b.unknown = static_cast<std::uint16_t>(b.unknown + d_unk);
}

Occupancy OccupancyMap::at_key(const Eigen::Vector3i& key) const {
  if (!spec_.contains(key)) return Occupancy::kUnknown;
  return static_cast<Occupancy>(state_[spec_.index(key)]);
}

Occupancy OccupancyMap::at(const Eigen::Vector3d& p_world) const {
  if (!p_world.allFinite()) return Occupancy::kUnknown;
  const Eigen::Vector3d g = (p_world - spec_.origin_m) / spec_.voxel_m;
  if (!detail::inside_grid(g, spec_.dims)) return Occupancy::kUnknown;
  return at_key(g.cast<int>());
}

std::size_t OccupancyMap::count(Occupancy state) const {
  return static_cast<std::size_t>(std::count(state_.begin(), state_.end(), static_cast<std::uint8_t>(state)));
}

template <typename VoxelTest>
VolumeStatus OccupancyMap::scan_region(const Eigen::Vector3i& lo_in, const Eigen::Vector3i& hi_in, bool outside,
                                       const QueryOptions& options, VoxelTest&& touches) const {
  VolumeStatus result = outside ? VolumeStatus::kUnknown : VolumeStatus::kFree;
  if (outside && options.stop_at_unknown) return result;
  const Eigen::Vector3i lo = lo_in.cwiseMax(0);
  const Eigen::Vector3i hi = hi_in.cwiseMin(spec_.dims - Eigen::Vector3i::Ones());
  if ((lo.array() > hi.array()).any()) return result;
  const Eigen::Vector3i blo = lo / kBrick, bhi = hi / kBrick;
  for (int bz = blo.z(); bz <= bhi.z(); ++bz)
    for (int by = blo.y(); by <= bhi.y(); ++by)
      for (int bx = blo.x(); bx <= bhi.x(); ++bx) {
        const BrickCounts& b = bricks_[static_cast<std::size_t>(bx + brick_dims_.x() * (by + brick_dims_.y() * bz))];
        if (b.occupied == 0 && (b.unknown == 0 || result == VolumeStatus::kUnknown)) continue;
        const int x0 = std::max(lo.x(), bx * kBrick), x1 = std::min(hi.x(), bx * kBrick + kBrick - 1);
        const int y0 = std::max(lo.y(), by * kBrick), y1 = std::min(hi.y(), by * kBrick + kBrick - 1);
        const int z0 = std::max(lo.z(), bz * kBrick), z1 = std::min(hi.z(), bz * kBrick + kBrick - 1);
        for (int z = z0; z <= z1; ++z)
          for (int y = y0; y <= y1; ++y) {
            const std::uint8_t* row = state_.data() + spec_.index({0, y, z});
            for (int x = x0; x <= x1; ++x) {
              const std::uint8_t s = row[x];
              if (s == kFreeByte) continue;
              if (s == kUnknownByte && result == VolumeStatus::kUnknown) continue;
              if (!touches(x, y, z)) continue;
              if (s == kOccupiedByte) return VolumeStatus::kOccupied;
              result = VolumeStatus::kUnknown;
              if (options.stop_at_unknown) return result;
            }
          }
      }
  return result;
}

VolumeStatus OccupancyMap::spheres(std::span<const Sphere> spheres, const QueryOptions& options) const {
  VolumeStatus worst = VolumeStatus::kFree;
  const double inv = 1.0 / spec_.voxel_m;
  for (const Sphere& s : spheres) {
    if (!s.center_m.allFinite() || !std::isfinite(s.radius_m)) return VolumeStatus::kOccupied;  // never "safe"
    const Eigen::Vector3d c = (s.center_m - spec_.origin_m) * inv;  // grid units
    const double r = std::max(0.0, s.radius_m) * inv;
    const Eigen::Vector3d lo_g = c.array() - r, hi_g = c.array() + r;
    const bool outside = (lo_g.array() < 0.0).any() || (hi_g.array() > spec_.dims.cast<double>().array()).any();
    const Eigen::Vector3i lo{static_cast<int>(std::floor(lo_g.x())), static_cast<int>(std::floor(lo_g.y())),
                             static_cast<int>(std::floor(lo_g.z()))};
    const Eigen::Vector3i hi{static_cast<int>(std::floor(hi_g.x())), static_cast<int>(std::floor(hi_g.y())),
                             static_cast<int>(std::floor(hi_g.z()))};
    const double r2 = r * r;
    const VolumeStatus st = scan_region(lo, hi, outside, options, [&](int x, int y, int z) {
      // Squared distance from the centre to the voxel cube [x, x+1) etc.
      const double dx = std::max({x - c.x(), 0.0, c.x() - (x + 1)});
      const double dy = std::max({y - c.y(), 0.0, c.y() - (y + 1)});
      const double dz = std::max({z - c.z(), 0.0, c.z() - (z + 1)});
      return dx * dx + dy * dy + dz * dz <= r2;
    });
    worst = std::max(worst, st);
    if (worst == VolumeStatus::kOccupied) return worst;
    if (worst == VolumeStatus::kUnknown && options.stop_at_unknown) return worst;
  }
  return worst;
}

void OccupancyMap::unknown_voxels(const Sphere& s, std::vector<std::uint32_t>& indices) const {
  if (!s.center_m.allFinite() || !std::isfinite(s.radius_m) || s.radius_m < 0.0) return;
  const double inv = 1.0 / spec_.voxel_m;
  const Eigen::Vector3d c = (s.center_m - spec_.origin_m) * inv;  // grid units
  const double r = s.radius_m * inv, r2 = r * r;
  const Eigen::Vector3d lo_g = c.array() - r, hi_g = c.array() + r;
  // The grid box, clipped (floor before the cast: a negative corner must not round towards 0).
  const Eigen::Vector3i lo = Eigen::Vector3i(static_cast<int>(std::floor(std::max(lo_g.x(), -1.0))),
                                             static_cast<int>(std::floor(std::max(lo_g.y(), -1.0))),
                                             static_cast<int>(std::floor(std::max(lo_g.z(), -1.0))))
                                 .cwiseMax(0);
  const Eigen::Vector3d top = spec_.dims.cast<double>();
  const Eigen::Vector3i hi = Eigen::Vector3i(static_cast<int>(std::floor(std::min(hi_g.x(), top.x()))),
                                             static_cast<int>(std::floor(std::min(hi_g.y(), top.y()))),
                                             static_cast<int>(std::floor(std::min(hi_g.z(), top.z()))))
                                 .cwiseMin(spec_.dims - Eigen::Vector3i::Ones());
  if ((lo.array() > hi.array()).any()) return;
  const auto gap = [](double v, int i) { return std::max({i - v, 0.0, v - (i + 1)}); };  // to the cube [i, i+1)
  const Eigen::Vector3i blo = lo / kBrick, bhi = hi / kBrick;
  for (int bz = blo.z(); bz <= bhi.z(); ++bz)
    for (int by = blo.y(); by <= bhi.y(); ++by)
      for (int bx = blo.x(); bx <= bhi.x(); ++bx) {
        if (bricks_[static_cast<std::size_t>(bx + brick_dims_.x() * (by + brick_dims_.y() * bz))].unknown == 0) continue;
        const int x0 = std::max(lo.x(), bx * kBrick), x1 = std::min(hi.x(), bx * kBrick + kBrick - 1);
        const int y0 = std::max(lo.y(), by * kBrick), y1 = std::min(hi.y(), by * kBrick + kBrick - 1);
        const int z0 = std::max(lo.z(), bz * kBrick), z1 = std::min(hi.z(), bz * kBrick + kBrick - 1);
        for (int z = z0; z <= z1; ++z) {
          const double dz = gap(c.z(), z);
          for (int y = y0; y <= y1; ++y) {
            const double dy = gap(c.y(), y), rest = r2 - dz * dz - dy * dy;
            if (rest < 0.0) continue;
            // The row's voxels within sqrt(rest) of the centre along x, each still tested exactly.
            const double w = std::sqrt(rest);
            const int xa = std::max(x0, static_cast<int>(std::floor(c.x() - w)) - 1);
            const int xb = std::min(x1, static_cast<int>(std::floor(c.x() + w)) + 1);
            const std::uint32_t row = spec_.index({0, y, z});
            for (int x = xa; x <= xb; ++x) {
              if (state_[row + static_cast<std::uint32_t>(x)] != kUnknownByte) continue;
              const double dx = gap(c.x(), x);
              if (dx * dx <= rest) indices.push_back(row + static_cast<std::uint32_t>(x));
            }
          }
        }
      }
}

VolumeStatus OccupancyMap::box(const geometry::Pose& T_world_box, const Eigen::Vector3d& half_extents_m,
                               const QueryOptions& options) const {
  if (!geometry::is_finite(T_world_box) || !half_extents_m.allFinite()) return VolumeStatus::kOccupied;
  const double inv = 1.0 / spec_.voxel_m;
  const Eigen::Matrix3d R = T_world_box.linear();
  const Eigen::Vector3d h = half_extents_m.cwiseAbs() * inv;               // grid units
  const Eigen::Vector3d t = (T_world_box.translation() - spec_.origin_m) * inv;
  const Eigen::Vector3d extent = R.cwiseAbs() * h;                         // world-axis half extents
  const Eigen::Vector3d lo_g = t - extent, hi_g = t + extent;
  const bool outside = (lo_g.array() < 0.0).any() || (hi_g.array() > spec_.dims.cast<double>().array()).any();
  const Eigen::Vector3i lo{static_cast<int>(std::floor(lo_g.x())), static_cast<int>(std::floor(lo_g.y())),
                           static_cast<int>(std::floor(lo_g.z()))};
  const Eigen::Vector3i hi{static_cast<int>(std::floor(hi_g.x())), static_cast<int>(std::floor(hi_g.y())),
                           static_cast<int>(std::floor(hi_g.z()))};
  // Voxel cube's projection radius on each box axis (half voxel = 0.5 grid units).
  const Eigen::Vector3d reach = h + 0.5 * R.cwiseAbs().colwise().sum().transpose();
  const Eigen::Matrix3d Rt = R.transpose();
  return scan_region(lo, hi, outside, options, [&](int x, int y, int z) {
    const Eigen::Vector3d p = Rt * (Eigen::Vector3d(x + 0.5, y + 0.5, z + 0.5) - t);
    return (p.cwiseAbs().array() <= reach.array()).all();
  });
}

VolumeStatus OccupancyMap::segment(const Eigen::Vector3d& a_world, const Eigen::Vector3d& b_world,
                                   const QueryOptions& options) const {
  if (!a_world.allFinite() || !b_world.allFinite()) return VolumeStatus::kOccupied;
  const Eigen::Vector3d g0 = (a_world - spec_.origin_m) / spec_.voxel_m;
  const Eigen::Vector3d g1 = (b_world - spec_.origin_m) / spec_.voxel_m;
  VolumeStatus result = VolumeStatus::kFree;
  if (!detail::inside_grid(g0, spec_.dims) || !detail::inside_grid(g1, spec_.dims)) {
    result = VolumeStatus::kUnknown;
    if (options.stop_at_unknown) return result;
  }
  double t0 = 0, t1 = 1;
  if (!detail::clip_to_grid(g0, g1, spec_.dims, t0, t1)) return VolumeStatus::kUnknown;
  const Eigen::Vector3d c0 = g0 + t0 * (g1 - g0), c1 = g0 + t1 * (g1 - g0);
  const std::uint8_t* st = state_.data();
  detail::traverse_index(c0, c1, spec_.dims, [&](std::uint32_t i) {
    const std::uint8_t s = st[i];
    if (s == kOccupiedByte) {
      result = VolumeStatus::kOccupied;
      return false;
    }
    if (s == kUnknownByte) {
      result = VolumeStatus::kUnknown;
      if (options.stop_at_unknown) return false;
    }
    return true;
  });
  return result;
}

std::size_t OccupancyMap::count_unknown_visible(const geometry::Pose& T_world_sensor, const sensor_model::SensorSpec& spec,
                                                int ray_stride) const {
  const sensor_model::RayTable rays(spec);
  return count_unknown_visible(T_world_sensor, rays, VisibilityOptions{ray_stride, -1.0, {}});
}

// Calls on_unknown(index) once per distinct unknown voxel seen from T_world_sensor: rays (every
// stride-th pixel) through free and unknown space, stopped by the first occupied voxel.
template <typename OnUnknown>
void OccupancyMap::visit_unknown_visible(const geometry::Pose& T_world_sensor, const sensor_model::RayTable& rays,
                                         const VisibilityOptions& options, OnUnknown&& on_unknown) const {
  if (!geometry::is_finite(T_world_sensor)) return;
  const auto& sspec = rays.spec();
  const double range = options.max_range_m > 0 ? options.max_range_m : sspec.max_range_m;
  const int stride = std::max(1, options.ray_stride);
  // Distinct voxels: a per-thread bit set over the grid, cleared through the list of touched words.
  thread_local std::vector<std::uint64_t> seen;
  thread_local std::vector<std::uint32_t> touched_words;
  const std::size_t words = (state_.size() + 63) / 64;
  if (seen.size() != words) seen.assign(words, 0);
  touched_words.clear();
  const Eigen::Matrix3d R = T_world_sensor.linear();
  const Eigen::Vector3d g0 = (T_world_sensor.translation() - spec_.origin_m) / spec_.voxel_m;
  const double range_g = range / spec_.voxel_m;
  const std::uint8_t* st = state_.data();
  for (int v = stride / 2; v < sspec.height; v += stride)
    for (int u = stride / 2; u < sspec.width; u += stride) {
      const int idx = v * sspec.width + u;
      if (!rays.in_cone(idx)) continue;
      const Eigen::Vector3d dir = R * rays.dir(idx).cast<double>();
      double ray_g = range_g;
      for (const Sphere& o : options.occluders)  // first entry into an occluder, in grid units
        if (const auto t = geometry::ray_sphere_entry(g0, dir, (o.center_m - spec_.origin_m) / spec_.voxel_m,
                                                      o.radius_m / spec_.voxel_m))
          ray_g = std::min(ray_g, *t);
      if (ray_g <= 0.0) continue;
      const Eigen::Vector3d g1 = g0 + dir * ray_g;
      double t0 = 0, t1 = 1;
      if (!detail::clip_to_grid(g0, g1, spec_.dims, t0, t1)) continue;
      // A ray that starts outside the grid enters it through unknown space only; start at entry.
      const Eigen::Vector3d c0 = g0 + t0 * (g1 - g0), c1 = g0 + t1 * (g1 - g0);
      detail::traverse_index(c0, c1, spec_.dims, [&](std::uint32_t i) {
        const std::uint8_t s = st[i];
        if (s == kOccupiedByte) return false;
        if (s == kUnknownByte) {
          std::uint64_t& w = seen[i >> 6];
          const std::uint64_t bit = 1ull << (i & 63);
          if (!(w & bit)) {
            if (w == 0) touched_words.push_back(i >> 6);
            w |= bit;
            on_unknown(i);
          }
        }
        return true;
      });
    }
  for (const std::uint32_t w : touched_words) seen[w] = 0;
}

std::size_t OccupancyMap::count_unknown_visible(const geometry::Pose& T_world_sensor, const sensor_model::RayTable& rays,
                                                const VisibilityOptions& options) const {
  std::size_t count = 0;
  visit_unknown_visible(T_world_sensor, rays, options, [&](std::uint32_t) { ++count; });
  return count;
}

WeightedVisibility OccupancyMap::weighted_unknown_visible(const geometry::Pose& T_world_sensor,
                                                          const sensor_model::RayTable& rays,
                                                          const VisibilityOptions& options,
                                                          const VoxelWeights& weights) const {
  WeightedVisibility out;
  visit_unknown_visible(T_world_sensor, rays, options, [&](std::uint32_t i) {
    ++out.unknown_seen;
    const float w = weights.at(spec_.key(i));
    if (w > 0.0f) {
      out.gain += w;
      ++out.weighted_seen;
    }
  });
  return out;
}

Expected<void> OccupancyMap::apply(const MapDelta& delta) {
  if (delta.base_version != version_)
    return fail(ErrorCode::kVersionMismatch,
                fmt::format("map delta {} -> {} does not apply to map version {}", delta.base_version, delta.new_version, version_));
  if (delta.new_version <= delta.base_version)
    return fail(ErrorCode::kInvalidArgument, fmt::format("map delta: new version {} not after base {}", delta.new_version, delta.base_version));
  const std::size_t n = state_.size();
  for (std::size_t k = 0; k < delta.changes.size(); ++k) {
    const auto& [i, s] = delta.changes[k];
    if (i >= n) return fail(ErrorCode::kInvalidArgument, fmt::format("map delta: index {} outside {} voxels", i, n));
    if (static_cast<std::uint8_t>(s) > 2) return fail(ErrorCode::kInvalidArgument, "map delta: invalid state");
    if (k > 0 && i <= delta.changes[k - 1].first) return fail(ErrorCode::kInvalidArgument, "map delta: indices not ascending");
  }
  for (const auto& [i, s] : delta.changes) set_state(i, s);
  version_ = delta.new_version;
  return {};
}

std::vector<std::uint8_t> OccupancyMap::encode_snapshot(int zstd_level) const {
  std::vector<std::uint8_t> out{'V', 'M', 'S', '1'};
  detail::put_u64(out, version_);
  for (int a = 0; a < 3; ++a) detail::put_u64(out, std::bit_cast<std::uint64_t>(spec_.origin_m[a]));
  detail::put_u64(out, std::bit_cast<std::uint64_t>(spec_.voxel_m));
  for (int a = 0; a < 3; ++a) detail::put_varint(out, static_cast<std::uint64_t>(spec_.dims[a]));
  std::vector<std::uint8_t> packed((state_.size() + 3) / 4, 0);
  for (std::size_t i = 0; i < state_.size(); ++i) packed[i >> 2] |= static_cast<std::uint8_t>(state_[i] << (2 * (i & 3)));
  std::vector<std::uint8_t> z(ZSTD_compressBound(packed.size()));
  const std::size_t n = ZSTD_compress(z.data(), z.size(), packed.data(), packed.size(), zstd_level);
  if (ZSTD_isError(n)) throw std::runtime_error("zstd compress failed");  // cannot fail with a bound-sized buffer
  out.insert(out.end(), z.begin(), z.begin() + static_cast<std::ptrdiff_t>(n));
  return out;
}

Expected<OccupancyMap> OccupancyMap::from_snapshot(std::span<const std::uint8_t> bytes) {
  detail::Reader r(bytes);
  if (!r.magic("VMS1")) return fail(ErrorCode::kInvalidArgument, "map snapshot: bad magic");
  const auto version = r.u64();
  GridSpec spec;
  for (int a = 0; a < 3; ++a) {
    const auto o = r.u64();
    if (!o) return fail(ErrorCode::kInvalidArgument, "map snapshot: truncated");
    spec.origin_m[a] = std::bit_cast<double>(*o);
  }
  const auto voxel = r.u64();
  if (!version || !voxel) return fail(ErrorCode::kInvalidArgument, "map snapshot: truncated");
  spec.voxel_m = std::bit_cast<double>(*voxel);
  for (int a = 0; a < 3; ++a) {
    const auto d = r.varint();
    if (!d || *d > 65536) return fail(ErrorCode::kInvalidArgument, "map snapshot: bad dims");
    spec.dims[a] = static_cast<int>(*d);
  }
  if (!spec.valid()) return fail(ErrorCode::kInvalidArgument, "map snapshot: invalid grid spec");
  if (spec.voxel_count() > kMaxSnapshotVoxels) {
    return fail(ErrorCode::kInvalidArgument, fmt::format("map snapshot: {}x{}x{} voxels, more than the {} allowed",
                                                         spec.dims.x(), spec.dims.y(), spec.dims.z(), kMaxSnapshotVoxels));
  }
  const auto frame = r.rest();
  const std::size_t expect = (spec.voxel_count() + 3) / 4;
  const unsigned long long size = ZSTD_getFrameContentSize(frame.data(), frame.size());
  if (size != expect) return fail(ErrorCode::kInvalidArgument, "map snapshot: payload size does not match the grid");
  // The map is allocated only once the frame has shown it holds the whole grid.
  auto packed = detail::decompress_exact(frame, expect, expect, "map snapshot");
  if (!packed) return std::unexpected(packed.error());
  OccupancyMap m(spec);
  for (std::size_t i = 0; i < m.state_.size(); ++i) {
    const std::uint8_t s = ((*packed)[i >> 2] >> (2 * (i & 3))) & 3u;
    if (s > 2) return fail(ErrorCode::kInvalidArgument, "map snapshot: invalid state");
    m.state_[i] = s;
  }
  m.version_ = *version;
  m.rebuild_summary();
  return m;
}

Expected<void> OccupancyMap::load_snapshot(std::span<const std::uint8_t> bytes) {
  auto m = from_snapshot(bytes);
  if (!m) return std::unexpected(m.error());
  *this = std::move(*m);
  return {};
}

bool OccupancyMap::same_states(const OccupancyMap& other) const {
  return spec_ == other.spec_ && state_ == other.state_;
}

std::size_t OccupancyMap::count_differences(const OccupancyMap& other) const {
  if (!(spec_ == other.spec_)) return state_.size();
  std::size_t n = 0;
  for (std::size_t i = 0; i < state_.size(); ++i) n += state_[i] != other.state_[i];
  return n;
}

}  // namespace vantage::map
