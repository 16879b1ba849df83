#include "vantage/map/scan_integrator.hpp"

#include <algorithm>
#include <bit>
#include <chrono>
#include <cmath>
#include <fmt/format.h>
#include <optional>
#include <thread>

#include "dda.hpp"
#include "ray_batch.hpp"

namespace vantage::map {
namespace {

using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }

bool same_geometry(const sensor_model::SensorSpec& a, const sensor_model::SensorSpec& b) {
  return a.width == b.width && a.height == b.height && a.fov_rad == b.fov_rad;
}

/// Robot spheres with a bounding box for a cheap reject before the per-sphere tests.
struct SelfFilter {
  std::span<const Sphere> spheres;
  Eigen::Vector3d lo, hi;
  explicit SelfFilter(std::span<const Sphere> s) : spheres(s) {
    lo.setConstant(std::numeric_limits<double>::infinity());
    hi = -lo;
    for (const Sphere& sp : s) {
      lo = lo.cwiseMin((sp.center_m.array() - sp.radius_m).matrix());
      hi = hi.cwiseMax((sp.center_m.array() + sp.radius_m).matrix());
    }
  }
  bool contains(const Eigen::Vector3d& p) const {
    if ((p.array() < lo.array()).any() || (p.array() > hi.array()).any()) return false;
    for (const Sphere& sp : spheres)
      if ((p - sp.center_m).squaredNorm() <= sp.radius_m * sp.radius_m) return true;
    return false;
  }
};

/// How a pixel's range is used: skipped, an endpoint (occupied), or a clearing ray without one.
enum class RayKind { kSkip, kHit, kClear };

struct Classified {
  RayKind kind;
  double length_m;
};

inline Classified classify(float r, const sensor_model::SensorSpec& spec, const IntegratorSettings& s) {
  if (std::isnan(r)) return {RayKind::kSkip, 0};
  if (std::isinf(r)) return r > 0 && s.clear_no_return ? Classified{RayKind::kClear, s.max_range_m} : Classified{RayKind::kSkip, 0};
  if (r < spec.min_range_m || r <= 0) return {RayKind::kSkip, 0};
  if (r > s.max_range_m) return s.clear_no_return ? Classified{RayKind::kClear, s.max_range_m} : Classified{RayKind::kSkip, 0};
  return {RayKind::kHit, r};
}

Expected<void> validate_inputs(const ProbabilisticMap& map, const sensor_model::RangeImage& image,
                               const geometry::Pose& T_world_sensor, std::span<const Sphere> robot_spheres,
                               const IntegratorSettings& settings) {
  if (auto ok = image.spec.validate(); !ok) return fail(ErrorCode::kInvalidArgument, "range image spec: " + ok.error().message);
  const auto expected = static_cast<std::size_t>(image.spec.width) * static_cast<std::size_t>(image.spec.height);
  if (image.ranges_m.size() != expected)
    return fail(ErrorCode::kInvalidArgument, fmt::format("range image {}: {} ranges for a {}x{} image", image.sequence,
                                                         image.ranges_m.size(), image.spec.width, image.spec.height));
  if (!geometry::is_finite(T_world_sensor) || !geometry::is_rigid(T_world_sensor, 1e-4))
    return fail(ErrorCode::kInvalidArgument, fmt::format("range image {}: sensor pose not finite or not rigid", image.sequence));
  const auto& g = map.spec();
  const Eigen::Vector3d o = T_world_sensor.translation();
  const Eigen::Vector3d outside = (g.origin_m - o).cwiseMax(o - g.max_corner_m()).cwiseMax(0.0);
  if (outside.norm() > settings.max_origin_outside_m)
    return fail(ErrorCode::kOutOfRange, fmt::format("range image {}: sensor at ({:.3f}, {:.3f}, {:.3f}) is {:.2f} m outside the workspace (limit {:.2f} m)",
                                                    image.sequence, o.x(), o.y(), o.z(), outside.norm(), settings.max_origin_outside_m));
  for (const Sphere& s : robot_spheres)
    if (!s.center_m.allFinite() || !std::isfinite(s.radius_m) || s.radius_m < 0)
      return fail(ErrorCode::kInvalidArgument, "robot sphere not finite or negative radius");
  return {};
}

}  // namespace

struct ScanIntegrator::Impl {
  std::optional<sensor_model::RayTable> rays;
  // Brick-ordered voxel sets: endpoints, misses of the two halves, endpoint claims of the halves.
  BrickBits hits, misses, misses2, claims, claims2;
  // Free-space segments of the two halves, collected and then marked in one batch each.
  std::vector<detail::Segment> segs1, segs2;
  // Per pixel: usable range (0 = no ray), and whether that ray ends in an occupied voxel.
  std::vector<float> range;
  // Pixel quadtree over a power-of-two square: per level, shortest range of the valid pixels in
  // the tile (+Inf if none) and the tile's representative pixel (-1 if none).
  int side = 0, levels = 0;
  std::vector<std::vector<float>> min_range;
  std::vector<std::vector<int>> rep;

  /// Classifies the pixels into usable ranges and marks the endpoint voxels (occupied) once each;
  /// returns on the robot itself are free space up to them, no obstacle.
  void mark_endpoints(const sensor_model::RangeImage& image, const Eigen::Matrix3d& R, const Eigen::Vector3d& o,
                      const SelfFilter& self, const GridSpec& g, double inv, const IntegratorSettings& settings,
                      ScanStats& st) {
    const sensor_model::RayTable& table = *rays;
    range.assign(static_cast<std::size_t>(table.size()), 0.f);
    for (const int idx : table.cone_pixels()) {
      const Classified c = classify(image.ranges_m[static_cast<std::size_t>(idx)], image.spec, settings);
      if (c.kind == RayKind::kSkip) continue;
      ++st.rays_used;
      range[static_cast<std::size_t>(idx)] = static_cast<float>(c.length_m);
      if (c.kind != RayKind::kHit) continue;
      const Eigen::Vector3d p = o + R * table.dir(idx).cast<double>() * c.length_m;
      if (self.contains(p)) {
        ++st.rays_self;
        continue;
      }
      const Eigen::Vector3d pg = (p - g.origin_m) * inv;
      if (detail::inside_grid(pg, g.dims)) {
        const Eigen::Vector3i k = pg.cast<int>();
        if (!hits.test_and_set(hits.pos(k.x(), k.y(), k.z()))) ++st.endpoints_distinct;
      }
    }
  }

  Expected<void> size_for(const GridSpec& g) {
    segs1.reserve(Tracer::kBatch);
    segs2.reserve(Tracer::kBatch);
    for (BrickBits* b : {&hits, &misses, &misses2, &claims, &claims2})
      if (auto ok = b->reset(g); !ok) return ok;
    return {};
  }

  void build_pyramid(const sensor_model::SensorSpec& spec) {
    side = 1;
    levels = 0;
    while (side < std::max(spec.width, spec.height)) {
      side *= 2;
      ++levels;
    }
    min_range.resize(static_cast<std::size_t>(levels) + 1);
    rep.resize(static_cast<std::size_t>(levels) + 1);
    auto& m0 = min_range[0];
    auto& r0 = rep[0];
    m0.assign(static_cast<std::size_t>(side) * static_cast<std::size_t>(side), std::numeric_limits<float>::infinity());
    r0.assign(m0.size(), -1);
    for (int v = 0; v < spec.height; ++v)
      for (int u = 0; u < spec.width; ++u) {
        const int p = v * spec.width + u;
        if (range[static_cast<std::size_t>(p)] > 0) {
          m0[static_cast<std::size_t>(v * side + u)] = range[static_cast<std::size_t>(p)];
          r0[static_cast<std::size_t>(v * side + u)] = p;
        }
      }
    for (int l = 1; l <= levels; ++l) {
      const int n = side >> l, nc = side >> (l - 1);
      auto& m = min_range[static_cast<std::size_t>(l)];
      auto& r = rep[static_cast<std::size_t>(l)];
      const auto& mc = min_range[static_cast<std::size_t>(l - 1)];
      const auto& rc = rep[static_cast<std::size_t>(l - 1)];
      m.assign(static_cast<std::size_t>(n) * static_cast<std::size_t>(n), 0.f);
      r.assign(m.size(), -1);
      for (int ty = 0; ty < n; ++ty)
        for (int tx = 0; tx < n; ++tx) {
          const std::size_t c00 = static_cast<std::size_t>((2 * ty) * nc + 2 * tx);
          const std::size_t c[4] = {c00, c00 + 1, c00 + static_cast<std::size_t>(nc), c00 + static_cast<std::size_t>(nc) + 1};
          float mn = std::numeric_limits<float>::infinity();
          for (const std::size_t k : c) mn = std::min(mn, mc[k]);
          // Prefer the pixel at the tile centre, so the bundle's ray runs through its middle.
          const int half = 1 << (l - 1);
          const int cu = tx * (1 << l) + half, cv = ty * (1 << l) + half;
          int best = -1;
          if (cu < side && cv < side) best = rep[0][static_cast<std::size_t>(cv * side + cu)];
          if (best < 0)
            for (const std::size_t k : {c[3], c[0], c[1], c[2]})
              if (rc[k] >= 0) {
                best = rc[k];
                break;
              }
          m[static_cast<std::size_t>(ty * n + tx)] = mn;
          r[static_cast<std::size_t>(ty * n + tx)] = best;
        }
    }
  }

  /// Traces the voxels from distance d0 to d1 along pixel p's ray, marking misses.
  struct Tracer {
    const GridSpec& g;
    const sensor_model::RayTable& rays;
    const Eigen::Matrix3d& R;
    Eigen::Vector3d origin_g;
    BrickBits& bits;
    BrickBits& claims;
    std::vector<detail::Segment>& batch;
    const std::vector<float>& range;
    const std::vector<double>& reach_m;  // per level: distance below which a tile is one bundle
    const Impl& im;
    bool dedup;
    int simd_lanes;
    double inv_voxel;
    int stop_run;
    std::size_t steps = 0, segments = 0;

    void segment(int p, double d0, double d1) {
      const Eigen::Vector3d dir = R * rays.dir(p).cast<double>() * inv_voxel;
      const Eigen::Vector3d a0 = origin_g + dir * d0, b0 = origin_g + dir * d1;
      double t0 = 0, t1 = 1;
      if (!detail::clip_to_grid(a0, b0, g.dims, t0, t1)) return;
      const Eigen::Vector3d a = a0 + t0 * (b0 - a0), b = a0 + t1 * (b0 - a0);
      ++segments;
      if (stop_run <= 0) {
        // Small batches stay in cache (and a first scan faults in no large buffer).
        batch.push_back({{a.x(), a.y(), a.z()}, {b.x(), b.y(), b.z()}});
        if (batch.size() >= kBatch) flush();
        return;
      }
      std::uint64_t* const out = bits.words();
      const detail::BitFields f = fields();
      // From the far end back: once `stop_run` voxels in a row were already cleared by
      // neighbouring rays, the rest of the way back is theirs too.
      int run = 0;
      const int limit = stop_run;
      steps += detail::traverse_fields(b, a, g.dims, f, [out, &run, limit](std::uint32_t i) {
        std::uint64_t& w = out[i >> 6];
        const std::uint64_t bit = 1ull << (i & 63);
        if (w & bit) return ++run < limit;
        w |= bit;
        run = 0;
        return true;
      });
    }

    static constexpr std::size_t kBatch = 256;

    detail::BitFields fields() const {
      return {{bits.offsets(0), bits.offsets(1), bits.offsets(2)}, {bits.axis_bits(0), bits.axis_bits(1), bits.axis_bits(2)}};
    }

    /// Marks the collected segments (every one lies on a real ray within its range).
    void flush() {
      steps += detail::mark_segments(batch, g.dims, fields(), bits.words(), simd_lanes);
      batch.clear();
    }

    void single(int p, double d0) {
      const double d1 = range[static_cast<std::size_t>(p)];
      if (d1 <= d0) return;
      if (dedup) {
        // Rays ending in one voxel share their far part: trace only the first.
        const Eigen::Vector3d e = origin_g + R * rays.dir(p).cast<double>() * (d1 * inv_voxel);
        if (detail::inside_grid(e, g.dims)) {
          const Eigen::Vector3i k = e.cast<int>();
          if (claims.test_and_set(claims.pos(k.x(), k.y(), k.z()))) return;
        }
      }
      segment(p, d0, d1);
    }

    void tile(int level, int tx, int ty, double d0) {
      const std::size_t t = static_cast<std::size_t>(ty * (im.side >> level) + tx);
      const int p = im.rep[static_cast<std::size_t>(level)][t];
      if (p < 0) return;
      if (level == 0) {
        single(p, d0);
        return;
      }
      const double d1 = std::min(reach_m[static_cast<std::size_t>(level)], static_cast<double>(im.min_range[static_cast<std::size_t>(level)][t]));
      if (d1 > d0) {
        segment(p, d0, d1);
        d0 = d1;
      }
      for (int k = 0; k < 4; ++k) tile(level - 1, 2 * tx + (k & 1), 2 * ty + (k >> 1), d0);
    }
  };
};

ScanIntegrator::ScanIntegrator(const IntegratorSettings& settings) : settings_(settings), impl_(std::make_unique<Impl>()) {
  if (!(settings_.max_range_m > 0) || !std::isfinite(settings_.max_range_m))
    throw ConfigError(fmt::format("mapping: max_range_m {} must be positive and finite", settings_.max_range_m));
  if (settings_.threads < 1 || settings_.threads > 2) throw ConfigError(fmt::format("mapping: threads {} must be 1 or 2", settings_.threads));
  if (!(settings_.bundle_width_voxels >= 0) || settings_.bundle_width_voxels > 8)
    throw ConfigError(fmt::format("mapping: bundle_width_voxels {} must be in [0, 8]", settings_.bundle_width_voxels));
}
ScanIntegrator::~ScanIntegrator() = default;
ScanIntegrator::ScanIntegrator(ScanIntegrator&&) noexcept = default;
ScanIntegrator& ScanIntegrator::operator=(ScanIntegrator&&) noexcept = default;

Expected<IntegrationResult> ScanIntegrator::integrate(ProbabilisticMap& map, const sensor_model::RangeImage& image,
                                                      std::span<const Sphere> robot_spheres) {
  return integrate(map, image, image.T_world_sensor, robot_spheres);
}

Expected<IntegrationResult> ScanIntegrator::integrate(ProbabilisticMap& map, const sensor_model::RangeImage& image,
                                                      const geometry::Pose& T_world_sensor, std::span<const Sphere> robot_spheres) {
  if (auto ok = validate_inputs(map, image, T_world_sensor, robot_spheres, settings_); !ok) return std::unexpected(ok.error());
  const auto t_start = Clock::now();
  Impl& im = *impl_;
  const GridSpec& g = map.spec();
  if (auto ok = im.size_for(g); !ok) return std::unexpected(ok.error());
  if (!im.rays || !same_geometry(im.rays->spec(), image.spec)) im.rays.emplace(image.spec);
  const auto& rays = *im.rays;

  ScanStats st;
  st.base_version = map.version();
  const Eigen::Matrix3d R = T_world_sensor.linear();
  const Eigen::Vector3d o = T_world_sensor.translation();
  const Eigen::Vector3d origin_g = (o - g.origin_m) / g.voxel_m;
  const SelfFilter self(robot_spheres);
  const double inv = 1.0 / g.voxel_m;

  im.mark_endpoints(image, R, o, self, g, inv, settings_, st);
  im.build_pyramid(image.spec);

  // Distance below which a level-l tile's rays stay within the bundle width of each other.
  const double pixel_rad = std::max(image.spec.fov_rad / image.spec.width, image.spec.fov_rad / image.spec.height);
  std::vector<double> reach(static_cast<std::size_t>(im.levels) + 1, 0.0);
  for (int l = 1; l <= im.levels; ++l)
    reach[static_cast<std::size_t>(l)] = settings_.bundle_width_voxels * g.voxel_m / (static_cast<double>(1 << l) * pixel_rad);
  const bool dedup = settings_.dedup_endpoints && settings_.bundle_width_voxels > 0;

  // Free space: the root's four quadrants in two fixed halves, each with its own claims, so the
  // result is the same with one thread or two. One thread writes both halves' misses into one set
  // (marking only ORs bits) unless the stop-after-cleared rule reads them.
  auto make_tracer = [&](BrickBits& bits, BrickBits& claims, std::vector<detail::Segment>& batch) {
    return Impl::Tracer{g, rays, R, origin_g, bits, claims, batch, im.range, reach, im, dedup, settings_.simd_lanes, inv, settings_.stop_after_cleared};
  };
  auto run_half = [&](Impl::Tracer& tr, int half) {
    if (im.levels == 0) {
      if (half == 0) tr.tile(0, 0, 0, 0.0);
      tr.flush();
      return;
    }
    const int l = im.levels - 1;
    // The root bundle's own segment (a few mm) is covered by its quadrants: start them at 0.
    for (int k = 2 * half; k < 2 * half + 2; ++k) tr.tile(l, k & 1, k >> 1, 0.0);
    tr.flush();
  };
  const bool shared_misses = settings_.threads < 2 && settings_.stop_after_cleared <= 0;
  Impl::Tracer tr1 = make_tracer(im.misses, im.claims, im.segs1);
  Impl::Tracer tr2 = make_tracer(shared_misses ? im.misses : im.misses2, im.claims2, im.segs2);
  if (settings_.threads >= 2) {
    std::thread t([&] { run_half(tr2, 1); });
    run_half(tr1, 0);
    t.join();
  } else {
    run_half(tr1, 0);
    run_half(tr2, 1);
  }
  st.ray_steps = tr1.steps + tr2.steps;
  st.rays_traced = tr1.segments + tr2.segments;
  if (shared_misses) im.misses.rebuild_mask();
  else im.misses.absorb(im.misses2);
  im.claims.clear();
  im.claims2.clear();
  st.trace_ms = ms_since(t_start);

  const auto t_update = Clock::now();
  IntegrationResult out;
  out.delta = map.update_bricks(im.hits, im.misses, settings_.threads, &st.free_distinct);
  st.update_ms = ms_since(t_update);
  st.new_version = out.delta.new_version;
  st.changed = out.delta.changes.size();
  st.total_ms = ms_since(t_start);
  out.stats = st;
  return out;
}

Expected<IntegrationResult> ScanIntegrator::seed_free(ProbabilisticMap& map, std::span<const Sphere> spheres,
                                                     const std::optional<HalfSpace>& above) {
  for (const Sphere& s : spheres)
    if (!s.center_m.allFinite() || !std::isfinite(s.radius_m) || s.radius_m < 0)
      return fail(ErrorCode::kInvalidArgument, "seed_free: sphere not finite or negative radius");
  if (above && (!above->point.allFinite() || !above->normal.allFinite() || std::abs(above->normal.norm() - 1.0) > 1e-6))
    return fail(ErrorCode::kInvalidArgument, "seed_free: half-space point not finite or normal not unit");
  const auto t_start = Clock::now();
  Impl& im = *impl_;
  const GridSpec& g = map.spec();
  if (auto ok = im.size_for(g); !ok) return std::unexpected(ok.error());
  ScanStats st;
  st.base_version = map.version();
  for (const Sphere& s : spheres) {
    const Eigen::Vector3i lo = g.key_at((s.center_m.array() - s.radius_m).matrix()).cwiseMax(0);
    const Eigen::Vector3i hi = g.key_at((s.center_m.array() + s.radius_m).matrix()).cwiseMin(g.dims - Eigen::Vector3i::Ones());
    const double r2 = s.radius_m * s.radius_m;
    // A voxel lies wholly above the plane when its centre is half its projected extent above it.
    const double half_extent = above ? 0.5 * g.voxel_m * above->normal.cwiseAbs().sum() : 0.0;
    for (int z = lo.z(); z <= hi.z(); ++z)
      for (int y = lo.y(); y <= hi.y(); ++y)
        for (int x = lo.x(); x <= hi.x(); ++x)
          if ((g.center({x, y, z}) - s.center_m).squaredNorm() <= r2 &&
              (!above || (g.center({x, y, z}) - above->point).dot(above->normal) >= half_extent)) {
            if (!im.misses.test_and_set(im.misses.pos(x, y, z))) ++st.free_distinct;
          }
  }
  IntegrationResult out;
  out.delta = map.update_bricks(im.hits, im.misses, 1);
  st.new_version = out.delta.new_version;
  st.changed = out.delta.changes.size();
  st.total_ms = st.update_ms = ms_since(t_start);
  out.stats = st;
  return out;
}

ExactTouched exact_touched(const GridSpec& g, const sensor_model::RangeImage& image, const sensor_model::RayTable& rays,
                           const IntegratorSettings& settings, std::span<const Sphere> robot_spheres) {
  ExactTouched out;
  std::vector<std::uint8_t> mark(g.voxel_count(), 0);  // bit0 miss, bit1 hit
  const Eigen::Matrix3d R = image.T_world_sensor.linear();
  const Eigen::Vector3d o = image.T_world_sensor.translation();
  const Eigen::Vector3d og = (o - g.origin_m) / g.voxel_m;
  const SelfFilter self(robot_spheres);
  for (const int idx : rays.cone_pixels()) {
    const Classified c = classify(image.ranges_m[static_cast<std::size_t>(idx)], image.spec, settings);
    if (c.kind == RayKind::kSkip) continue;
    const Eigen::Vector3d p = o + R * rays.dir(idx).cast<double>() * c.length_m;
    const Eigen::Vector3d pg = (p - g.origin_m) / g.voxel_m;
    const bool hit = c.kind == RayKind::kHit && !self.contains(p);
    double t0 = 0, t1 = 1;
    if (detail::clip_to_grid(og, pg, g.dims, t0, t1)) {
      const Eigen::Vector3d a = og + t0 * (pg - og), b = og + t1 * (pg - og);
      out.ray_steps += detail::traverse(a, b, g.dims, [&](int x, int y, int z) {
        mark[g.index({x, y, z})] |= 1;
        return true;
      });
    }
    if (hit && detail::inside_grid(pg, g.dims)) mark[g.index(pg.cast<int>())] |= 2;
  }
  for (std::size_t i = 0; i < mark.size(); ++i) {
    if (mark[i] & 2) out.hits.push_back(static_cast<std::uint32_t>(i));
    else if (mark[i] & 1) out.misses.push_back(static_cast<std::uint32_t>(i));
  }
  return out;
}

}  // namespace vantage::map
