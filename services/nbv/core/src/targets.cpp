#include "vantage/nbv/targets.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <string>

#include "vantage/map/occupancy_map.hpp"

namespace vantage::nbv {
namespace {

std::uint64_t pack(const Eigen::Vector3i& k, std::uint64_t kind) {
  // 21 bits per axis (offset so negative cells pack), 1 bit for the kind
  const auto u = [](int v) { return static_cast<std::uint64_t>(static_cast<std::int64_t>(v) + (1 << 20)) & 0x1FFFFFULL; };
  return (u(k.x()) << 43) | (u(k.y()) << 22) | (u(k.z()) << 1) | kind;
}

// The targets of one range image, pixel pair by pixel pair (extract_targets).
struct Extractor {
  const sensor_model::RangeImage& image;
  const sensor_model::RayTable& rays;
  const geometry::Pose& T_world_sensor;
  const Eigen::AlignedBox3d& roi;
  const TargetSettings& settings;
  ExtractionStats& st;
  std::vector<Target> out;

  float range(int i) const { return image.ranges_m[static_cast<std::size_t>(i)]; }
  bool finite_in_cone(int i) const { return std::isfinite(range(i)) && rays.in_cone(i); }
  Eigen::Vector3d point(int i, double r) const {
    return Eigen::Vector3d(T_world_sensor * (rays.dir(i).cast<double>() * r));
  }
  void keep(Target& t) {
    t.scan_sequence = image.sequence;
    t.sensor_origin_m = T_world_sensor.translation();
    if (!roi.contains(t.position_m)) {
      ++st.outside_roi;
      return;
    }
    out.push_back(t);
  }
  // The offset of an occlusion line's targets from its ends; none when the line has no length.
  std::optional<double> offset_on(const Eigen::Vector3d& pb1, const Eigen::Vector3d& pb2) const {
    const double len = (pb2 - pb1).norm();
    if (!(len > 0.0)) return std::nullopt;
    return std::min(settings.offset_m, settings.max_offset_fraction * len);
  }
  // The target `off` along the occlusion line from its end `surface` towards its end `other`.
  static Target along(TargetKind kind, const Eigen::Vector3d& surface, const Eigen::Vector3d& other, double off) {
    Target t;
    t.kind = kind;
    t.position_m = surface + off * (other - surface).normalized();
    t.surface_m = surface;
    t.other_end_m = other;
    return t;
  }
  // The paper's rule: a range jump between two returns is an occlusion line P_b1 (near) - P_b2 (far).
  void jump(int ia, int ib) {
    const float ra = range(ia), rb = range(ib);
    const double near_r = std::min(ra, rb);
    const double step = std::fabs(static_cast<double>(ra) - static_cast<double>(rb));
    if (!(step > std::max(settings.min_jump_m, settings.relative_jump * near_r))) return;
    ++st.discontinuities;
    const bool a_near = ra < rb;
    const Eigen::Vector3d pb1 = a_near ? point(ia, ra) : point(ib, rb);  // occluding surface
    const Eigen::Vector3d pb2 = a_near ? point(ib, rb) : point(ia, ra);  // occluded surface
    const auto off = offset_on(pb1, pb2);
    if (!off) return;
    Target t1 = along(TargetKind::kNearEdge, pb1, pb2, *off);
    Target t2 = along(TargetKind::kFarSide, pb2, pb1, *off);
    keep(t1);
    keep(t2);
  }
  // A return at `ia` bordering empty space at `ib` (no return within max range). The same rule
  // places its P_t1, with the occlusion line's far end P_b2 on ib's ray at max range: the nearest
  // any surface on that ray can be, which is what a far background's jump gives too. The line then
  // runs from P_b1 almost along the ray, so P_t1 lies offset_m behind the outline, in the shadow
  // the object casts, where its unseen surface continues (the paper's reason (i)); the fraction
  // cap never binds there. No P_t2: nothing was seen at the far end. A return beyond the ROI is
  // not empty space: behind the object it is a jump already, beside it (a support) no occlusion.
  void silhouette(int ia, int ib) {
    ++st.silhouettes;
    const Eigen::Vector3d pb1 = point(ia, range(ia));
    const Eigen::Vector3d pb2 = point(ib, image.spec.max_range_m);
    const auto off = offset_on(pb1, pb2);
    if (!off) return;
    Target t = along(TargetKind::kNearEdge, pb1, pb2, *off);
    keep(t);
  }
  // From the return at (u, v) one step (du, dv) at a time, over at most silhouette_gap_px invalid
  // pixels, to the first pixel that holds anything: empty (+Inf) makes it a silhouette.
  void outline(int u, int v, int du, int dv) {
    const int w = image.spec.width, h = image.spec.height;
    for (int k = 1; k <= settings.silhouette_gap_px + 1; ++k) {
      const int ub = u + k * du, vb = v + k * dv;
      if (ub < 0 || ub >= w || vb < 0 || vb >= h) return;
      const int ib = vb * w + ub;
      if (!rays.in_cone(ib)) return;  // the edge of the field of view hides nothing
      const float rb = range(ib);
      if (std::isnan(rb)) continue;
      if (rb == std::numeric_limits<float>::infinity()) silhouette(v * w + u, ib);
      return;  // a return or too close: not empty space
    }
  }
  // Each unordered pixel pair once; a silhouette is looked for from whichever end has the return,
  // outwards, so every (return, direction) is tried once.
  void consider(int u, int v, int du, int dv) {
    const int w = image.spec.width;
    const int ia = v * w + u, ib = (v + dv) * w + (u + du);
    const bool fa = finite_in_cone(ia), fb = finite_in_cone(ib);
    if (fa && fb) return jump(ia, ib);
    if (!settings.silhouette_targets) return;
    if (fa) outline(u, v, du, dv);
    if (fb) outline(u + du, v + dv, -du, -dv);
  }
};

}  // namespace

Expected<void> TargetSettings::validate() const {
  auto bad = [](const std::string& what) { return fail(ErrorCode::kInvalidArgument, "nbv targets: " + what); };
  if (!(min_jump_m > 0.0) || !std::isfinite(min_jump_m)) return bad("min_jump_m must be > 0");
  if (!(relative_jump >= 0.0) || !std::isfinite(relative_jump)) return bad("relative_jump must be >= 0");
  if (!(offset_m > 0.0) || !std::isfinite(offset_m)) return bad("offset_m must be > 0");
  if (!(max_offset_fraction > 0.0 && max_offset_fraction <= 0.5)) return bad("max_offset_fraction must be in (0, 0.5]");
  if (!(spacing_m > 0.0) || !std::isfinite(spacing_m)) return bad("spacing_m must be > 0");
  if (!(seen_radius_m >= 0.0) || !std::isfinite(seen_radius_m)) return bad("seen_radius_m must be >= 0");
  if (max_targets == 0) return bad("max_targets must be > 0");
  if (max_misses < 0 || max_misses > 255) return bad("max_misses must be in 0..255");
  if (frontier_max_misses < 0 || frontier_max_misses > 255) return bad("frontier_max_misses must be in 0..255");
  if (!(near_occluder_m >= 0.0) || !std::isfinite(near_occluder_m)) return bad("near_occluder_m must be >= 0");
  if (silhouette_gap_px < 0 || silhouette_gap_px > 16) return bad("silhouette_gap_px must be in 0..16");
  return {};
}

Expected<std::vector<Target>> extract_targets(const sensor_model::RangeImage& image, const sensor_model::RayTable& rays,
                                              const geometry::Pose& T_world_sensor, const Eigen::AlignedBox3d& roi,
                                              const TargetSettings& settings, ExtractionStats* stats) {
  if (auto ok = image.validate(); !ok) return std::unexpected(ok.error());
  if (!geometry::is_finite(T_world_sensor) || !geometry::is_rigid(T_world_sensor, 1e-4))
    return fail(ErrorCode::kInvalidArgument, "nbv targets: scan pose is not a finite rigid transform");
  const auto& spec = image.spec;
  if (rays.size() != spec.pixel_count() || rays.spec().width != spec.width || rays.spec().height != spec.height ||
      rays.spec().fov_rad != spec.fov_rad)
    return fail(ErrorCode::kInvalidArgument, "nbv targets: ray table does not match the image's sensor spec");
  ExtractionStats local;
  Extractor x{image, rays, T_world_sensor, roi, settings, stats ? *stats : local, {}};
  for (int v = 0; v < spec.height; ++v) {
    for (int u = 0; u < spec.width; ++u) {
      if (u + 1 < spec.width) x.consider(u, v, 1, 0);
      if (v + 1 < spec.height) x.consider(u, v, 0, 1);
      if (settings.diagonal_neighbours && u + 1 < spec.width && v + 1 < spec.height) x.consider(u, v, 1, 1);
      if (settings.diagonal_neighbours && u > 0 && v + 1 < spec.height) x.consider(u, v, -1, 1);
    }
  }
  return std::move(x.out);
}

TargetSet::TargetSet(const TargetSettings& settings, const Eigen::AlignedBox3d& roi) : settings_(settings), roi_(roi) {
  if (auto ok = settings_.validate(); !ok) throw ConfigError(ok.error().message);
  if (roi_.isEmpty() || !roi_.min().allFinite() || !roi_.max().allFinite())
    throw ConfigError("nbv targets: empty or non-finite region of interest");
}

std::uint64_t TargetSet::cell_key(const Eigen::Vector3d& p, TargetKind kind) const {
  const Eigen::Vector3i k = (p / settings_.spacing_m).array().floor().cast<int>();
  return pack(k, kind == TargetKind::kNearEdge ? 1 : 0);
}

void TargetSet::rebuild_cells() {
  cells_.clear();
  for (const Target& t : targets_) ++cells_[cell_key(t.position_m, t.kind)];
}

void TargetSet::clear() {
  targets_.clear();
  cells_.clear();
}

std::size_t TargetSet::remove_seen(std::span<const Eigen::Vector3f> hits) {
  if (targets_.empty() || hits.empty() || settings_.seen_radius_m <= 0.0) return 0;
  // hash the hits by cells of seen_radius; a target checks its 27 neighbouring cells
  const double r = settings_.seen_radius_m;
  std::unordered_map<std::uint64_t, std::vector<Eigen::Vector3f>> grid;
  for (const auto& h : hits) {
    if (!h.allFinite()) continue;
    grid[pack((h.cast<double>() / r).array().floor().cast<int>(), 0)].push_back(h);
  }
  const std::size_t before = targets_.size();
  const float r2 = static_cast<float>(r * r);
  std::erase_if(targets_, [&](const Target& t) {
    const Eigen::Vector3i k = (t.position_m / r).array().floor().cast<int>();
    const Eigen::Vector3f p = t.position_m.cast<float>();
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          auto it = grid.find(pack(k + Eigen::Vector3i(dx, dy, dz), 0));
          if (it == grid.end()) continue;
          for (const auto& h : it->second)
            if ((h - p).squaredNorm() <= r2) return true;
        }
    return false;
  });
  const std::size_t removed = before - targets_.size();
  if (removed) rebuild_cells();
  return removed;
}

std::size_t TargetSet::prune_resolved(const map::OccupancyMap& map) {
  const std::size_t before = targets_.size();
  std::erase_if(targets_, [&](const Target& t) {
    const Eigen::Vector3i k = map.spec().key_at(t.position_m);
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx)
          if (map.at_key(k + Eigen::Vector3i(dx, dy, dz)) == map::Occupancy::kUnknown) return false;
    return true;
  });
  const std::size_t removed = before - targets_.size();
  if (removed) rebuild_cells();
  return removed;
}

void TargetSet::weigh_evidence(const sensor_model::RangeImage& image, const geometry::Pose& T_world_sensor,
                               ExtractionStats& st) {
  const auto& spec = image.spec;
  const Eigen::Vector3d origin = T_world_sensor.translation();
  const Eigen::Matrix3d R_sensor_world = T_world_sensor.linear().transpose();
  const double cos_breakdown = std::cos(spec.breakdown_angle_rad);
  const std::size_t before = targets_.size();
  std::erase_if(targets_, [&](Target& t) {
    if (t.normal.isZero()) return false;  // not searched yet (normals come with the next plan)
    const Eigen::Vector3d v = origin - t.position_m;
    const double dist = v.norm();
    if (!(dist >= spec.min_range_m && dist <= spec.max_range_m) || v.dot(t.normal) < cos_breakdown * dist) return false;
    const auto pixel = sensor_model::pixel_towards(spec, R_sensor_world * (-v / dist));  // nearest the target
    if (!pixel) return false;
    ++st.in_view;
    const double r = image.ranges_m[static_cast<std::size_t>(*pixel)];
    const double tolerance = std::max(settings_.seen_radius_m, 3.0 * spec.noise_sigma_m(dist));
    if (std::isfinite(r) && r >= dist - tolerance) {
      ++st.seen_through;  // returned at or beyond it: the space at the target has been seen
      return true;
    }
    if (std::isfinite(r) && dist - r > settings_.near_occluder_m) return false;  // occluded by new geometry
    ++st.missed;
    if (t.misses < 255) ++t.misses;
    if (settings_.max_misses == 0 || t.misses < settings_.max_misses) return false;
    ++st.removed_missed;
    return true;
  });
  if (targets_.size() != before) rebuild_cells();
}

Expected<ExtractionStats> TargetSet::add_scan(const sensor_model::RangeImage& image, const sensor_model::RayTable& rays,
                                              const geometry::Pose& T_world_sensor) {
  ExtractionStats st;
  auto fresh = extract_targets(image, rays, T_world_sensor, roi_, settings_, &st);
  if (!fresh) return std::unexpected(fresh.error());
  // the earlier targets this scan saw
  std::vector<Eigen::Vector3f> hits;
  hits.reserve(image.ranges_m.size() / 2);
  for (int i = 0; i < rays.size(); ++i) {
    const float r = image.ranges_m[static_cast<std::size_t>(i)];
    if (std::isfinite(r) && rays.in_cone(i))
      hits.push_back((T_world_sensor * (rays.dir(i).cast<double>() * static_cast<double>(r))).cast<float>());
  }
  st.removed_seen = remove_seen(hits);
  weigh_evidence(image, T_world_sensor, st);
  for (Target& t : *fresh) {
    auto& n = cells_[cell_key(t.position_m, t.kind)];
    if (n > 0) {
      ++st.duplicates;
      continue;
    }
    if (targets_.size() >= settings_.max_targets) {
      ++st.over_capacity;
      continue;
    }
    ++n;
    t.id = next_id_++;
    targets_.push_back(t);
    ++st.added;
  }
  return st;
}

}  // namespace vantage::nbv
