#include "vantage/nbv/search.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <string>

#include "vantage/core/parallel.hpp"
#include "visibility.hpp"

namespace vantage::nbv {
namespace {

using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

// Crossings of the cap's silhouette kept per phi column; a column with more is tested whole.
constexpr int kMaxCross = 8;

}  // namespace

Expected<void> SearchSettings::validate() const {
  auto bad = [](const std::string& what) { return fail(ErrorCode::kInvalidArgument, "nbv search: " + what); };
  if (!(breakdown_angle_rad > 0.0 && breakdown_angle_rad < ViewpointSpace::kPi / 2.0))
    return bad("breakdown_angle_rad must be in (0, pi/2)");
  if (!(fov_rad > 0.0 && fov_rad < ViewpointSpace::kPi)) return bad("fov_rad must be in (0, pi)");
  if (!(min_range_m >= 0.0 && max_range_m > min_range_m && std::isfinite(max_range_m)))
    return bad("need 0 <= min_range_m < max_range_m < inf");
  if (silhouette_samples < 8 || silhouette_samples > 4096) return bad("silhouette_samples must be in 8..4096");
  if (cap_padding_rows < 0 || cap_padding_rows > 64) return bad("cap_padding_rows must be in 0..64");
  if (direction_bins < 1 || direction_bins > 256) return bad("direction_bins must be in 1..256");
  if (threads < 0 || threads > 256) return bad("threads must be in 0..256");
  if (!(occlusion.target_clearance_m >= 0.0) || !std::isfinite(occlusion.target_clearance_m))
    return bad("occlusion.target_clearance_m must be >= 0");
  return {};
}

NbvSearch::NbvSearch(const ViewpointSpace& space, const SearchSettings& settings)
    : space_(space), settings_(settings) {
  if (auto ok = settings_.validate(); !ok) throw ConfigError(ok.error().message);
  cos_breakdown_ = std::cos(settings_.breakdown_angle_rad);
  const double half_fov = settings_.fov_rad / 2.0;
  cos_half_fov_ = static_cast<float>(std::cos(half_fov));

  // Orientation-cone lookup on a cube map of ranging-ray directions. A bin lists every orientation
  // cell within (half fov + the bin's angular radius + a rounding margin) of the bin centre, so it
  // holds all cells whose cone may contain any direction in the bin; the exact test follows.
  const int B = settings_.direction_bins;
  const std::uint32_t no = space_.orientation_count();
  bin_offsets_.reserve(static_cast<std::size_t>(6 * B * B) + 1);
  bin_offsets_.push_back(0);
  for (int face = 0; face < 6; ++face) {
    const int axis = face / 2;
    const double sign = (face % 2 == 0) ? 1.0 : -1.0;
    const int e1 = axis == 0 ? 1 : 0, e2 = axis == 2 ? 1 : 2;
    auto dir = [&](double u, double v) {
      Eigen::Vector3d d;
      d[axis] = sign;
      d[e1] = u;
      d[e2] = v;
      return d.normalized();
    };
    for (int ib = 0; ib < B; ++ib) {
      for (int ia = 0; ia < B; ++ia) {
        const double u0 = -1.0 + 2.0 * ia / B, u1 = -1.0 + 2.0 * (ia + 1) / B;
        const double v0 = -1.0 + 2.0 * ib / B, v1 = -1.0 + 2.0 * (ib + 1) / B;
        const Eigen::Vector3d c = dir(0.5 * (u0 + u1), 0.5 * (v0 + v1));
        double radius = 0.0;
        for (const auto& corner : {dir(u0, v0), dir(u0, v1), dir(u1, v0), dir(u1, v1)})
          radius = std::max(radius, std::acos(std::clamp(c.dot(corner), -1.0, 1.0)));
        const double reach = half_fov + radius + 1e-4;
        const double cos_reach = reach >= ViewpointSpace::kPi ? -2.0 : std::cos(reach);
        std::uint32_t o = 0;
        while (o < no) {
          while (o < no && space_.axis(o).dot(c) < cos_reach) ++o;
          if (o >= no) break;
          const std::uint32_t start = o;
          while (o < no && space_.axis(o).dot(c) >= cos_reach && o - start < 65535) ++o;
          run_start_.push_back(static_cast<std::uint16_t>(start));
          run_length_.push_back(static_cast<std::uint16_t>(o - start));
        }
        bin_offsets_.push_back(static_cast<std::uint32_t>(run_start_.size()));
      }
    }
  }
}

std::uint32_t NbvSearch::direction_bin(float x, float y, float z) const {
  const float fx = std::fabs(x), fy = std::fabs(y), fz = std::fabs(z);
  int axis;
  float m, u, v, s;
  if (fx >= fy && fx >= fz) {
    axis = 0; m = fx; s = x; u = y; v = z;
  } else if (fy >= fz) {
    axis = 1; m = fy; s = y; u = x; v = z;
  } else {
    axis = 2; m = fz; s = z; u = x; v = y;
  }
  const int face = axis * 2 + (s < 0.0f ? 1 : 0);
  const int B = settings_.direction_bins;
  const float inv = 1.0f / m;
  const int ia = std::clamp(static_cast<int>((u * inv + 1.0f) * 0.5f * static_cast<float>(B)), 0, B - 1);
  const int ib = std::clamp(static_cast<int>((v * inv + 1.0f) * 0.5f * static_cast<float>(B)), 0, B - 1);
  return static_cast<std::uint32_t>((face * B + ib) * B + ia);
}

Expected<std::vector<SearchTarget>> NbvSearch::sanitize(std::span<const SearchTarget> targets) {
  std::vector<SearchTarget> out;
  out.reserve(targets.size());
  for (std::size_t i = 0; i < targets.size(); ++i) {
    const auto& t = targets[i];
    if (!t.position_m.allFinite())
      return fail(ErrorCode::kInvalidArgument, "target " + std::to_string(i) + ": non-finite position");
    const double len = t.normal.norm();
    if (!std::isfinite(len) || len < 1e-9)
      return fail(ErrorCode::kInvalidArgument, "target " + std::to_string(i) + ": normal is zero or non-finite");
    out.push_back({t.position_m, t.normal / len});
  }
  return out;
}

// Projects the target's observation cone onto sphere `sphere`: the silhouette (the cone's
// boundary rays cut with the sphere) is sampled, refined until each edge spans less than one phi
// column, and scan-converted column by column (crossings sorted in theta, toggled from the north
// pole's state) into at most two theta-row intervals per column, padded for the exact test.
void NbvSearch::fill_cap(const SearchTarget& target, int sphere, Interval* columns) const {
  const int nt = space_.n_theta(), np = space_.n_phi();
  const double r = space_.settings().radii_m[static_cast<std::size_t>(sphere)];
  const Eigen::Vector3d q = target.position_m - space_.center();
  const double cc = q.squaredNorm() - r * r;
  const auto full = Interval{0, static_cast<std::uint16_t>(nt - 1)};
  const auto none = Interval{1, 0};
  if (cc >= -1e-9 * r * r) {  // target on or outside the sphere: the cap is no disk; test every cell
    for (int j = 0; j < np; ++j) {
      columns[2 * j] = full;
      columns[2 * j + 1] = none;
    }
    return;
  }
  const Eigen::Vector3d& n = target.normal;
  const Eigen::Vector3d e1 = n.unitOrthogonal(), e2 = n.cross(e1);
  const double cb = cos_breakdown_, sb = std::sin(settings_.breakdown_angle_rad);
  struct Sil {
    double a, theta, phi;
  };
  auto sample = [&](double a) {
    const Eigen::Vector3d w = cb * n + sb * (std::cos(a) * e1 + std::sin(a) * e2);
    const double b = q.dot(w);
    const double t = -b + std::sqrt(b * b - cc);
    const Eigen::Vector3d p = q + t * w;
    double phi = std::atan2(p.y(), p.x());
    if (phi < 0.0) phi += 2.0 * ViewpointSpace::kPi;
    return Sil{a, std::acos(std::clamp(p.z() / r, -1.0, 1.0)), phi};
  };
  const double dphi = 2.0 * ViewpointSpace::kPi / np;
  auto wrap = [](double x) {  // to (-pi, pi]
    while (x > ViewpointSpace::kPi) x -= 2.0 * ViewpointSpace::kPi;
    while (x <= -ViewpointSpace::kPi) x += 2.0 * ViewpointSpace::kPi;
    return x;
  };

  thread_local std::vector<double> cross_store;
  thread_local std::vector<int> ncross_store;
  cross_store.resize(static_cast<std::size_t>(np) * kMaxCross);
  ncross_store.assign(static_cast<std::size_t>(np), 0);
  double* cross_all = cross_store.data();
  int* ncross = ncross_store.data();
  auto cross = [&](int j) { return cross_all + static_cast<std::size_t>(j) * kMaxCross; };
  auto add_edge = [&](const Sil& s0, const Sil& s1) {
    const double d = wrap(s1.phi - s0.phi);
    if (d == 0.0) return;
    const double lo = d > 0 ? s0.phi : s0.phi + d, hi = d > 0 ? s0.phi + d : s0.phi;
    // columns whose centre phi_j (mod 2 pi) lies in [lo, hi)
    const int j0 = static_cast<int>(std::ceil(lo / dphi - 0.5)), j1 = static_cast<int>(std::ceil(hi / dphi - 0.5));
    for (int jj = j0; jj < j1; ++jj) {
      const double phi_c = (jj + 0.5) * dphi;
      const double f = (phi_c - s0.phi) / d;
      const int j = ((jj % np) + np) % np;
      if (ncross[j] < kMaxCross) cross(j)[ncross[j]] = s0.theta + f * (s1.theta - s0.theta);
      ++ncross[j];
    }
  };
  // Refine an edge until its azimuth span is below half a column (near a pole the silhouette
  // sweeps many columns quickly; linear interpolation is only trusted over short edges).
  auto refine = [&](auto&& self, const Sil& s0, const Sil& s1, int depth) -> void {
    if (depth < 12 && std::fabs(wrap(s1.phi - s0.phi)) > 0.5 * dphi) {
      const Sil mid = sample(0.5 * (s0.a + s1.a));
      self(self, s0, mid, depth + 1);
      self(self, mid, s1, depth + 1);
      return;
    }
    add_edge(s0, s1);
  };
  const int m = settings_.silhouette_samples;
  const Sil first = sample(0.0);
  Sil prev = first;
  for (int k = 1; k <= m; ++k) {
    const Sil cur = k == m ? Sil{2.0 * ViewpointSpace::kPi, first.theta, first.phi}
                           : sample(2.0 * ViewpointSpace::kPi * k / m);
    refine(refine, prev, cur, 0);
    prev = cur;
  }

  scan_convert(q, r, n, cross_all, ncross, columns);
}

// Scan conversion, column by column: the crossings sorted in theta and toggled from the north
// pole's state into at most two theta-row intervals per column, padded for the exact test; a
// column whose crossings do not add up is tested whole.
void NbvSearch::scan_convert(const Eigen::Vector3d& q, double r, const Eigen::Vector3d& n, double* cross_all,
                             const int* ncross, Interval* columns) const {
  const int nt = space_.n_theta(), np = space_.n_phi();
  const double cb = cos_breakdown_;
  const double dtheta = ViewpointSpace::kPi / nt;
  const auto full = Interval{0, static_cast<std::uint16_t>(nt - 1)};
  const auto none = Interval{1, 0};
  auto cross = [&](int j) { return cross_all + static_cast<std::size_t>(j) * kMaxCross; };
  auto pole_inside = [&](double z) {
    const Eigen::Vector3d v = Eigen::Vector3d(0, 0, z * r) - q;
    return v.dot(n) >= cb * v.norm();
  };
  const bool north = pole_inside(1.0), south = pole_inside(-1.0);
  const int pad = settings_.cap_padding_rows;
  auto rows = [&](double a, double b) {  // rows whose centre theta lies in [a, b], padded
    const int lo = std::max(0, static_cast<int>(std::ceil(a / dtheta - 0.5)) - pad);
    const int hi = std::min(nt - 1, static_cast<int>(std::floor(b / dtheta - 0.5)) + pad);
    return Interval{static_cast<std::uint16_t>(std::min(lo, nt - 1)), static_cast<std::uint16_t>(std::max(hi, 0))};
  };
  for (int j = 0; j < np; ++j) {
    Interval* out = columns + 2 * j;
    out[0] = none;
    out[1] = none;
    const int k = ncross[j];
    if (k > kMaxCross || ((k % 2 == 1) != (north != south))) {  // inconsistent: test the whole column
      out[0] = full;
      continue;
    }
    double* c = cross(j);
    std::sort(c, c + k);
    Interval iv[kMaxCross / 2 + 1];
    int count = 0;
    bool inside = north;
    double start = 0.0;
    for (int e = 0; e < k; ++e) {
      if (inside) iv[count++] = rows(start, c[e]);
      else start = c[e];
      inside = !inside;
    }
    if (inside) iv[count++] = rows(start, ViewpointSpace::kPi);
    if (count == 0) continue;
    if (count <= kIntervalsPerColumn) {
      for (int e = 0; e < count; ++e) out[e] = iv[e];
    } else {
      out[0] = Interval{iv[0].lo, iv[count - 1].hi};
    }
  }
}

std::vector<std::uint32_t> NbvSearch::cap_positions(const SearchTarget& target, int sphere) const {
  std::vector<std::uint32_t> out;
  std::vector<Interval> cols(static_cast<std::size_t>(space_.n_phi()) * kIntervalsPerColumn);
  fill_cap(target, sphere, cols.data());
  for (int j = 0; j < space_.n_phi(); ++j) {
    for (int q = 0; q < kIntervalsPerColumn; ++q) {
      const Interval iv = cols[static_cast<std::size_t>(2 * j + q)];
      for (int i = iv.lo; i <= iv.hi; ++i) {
        const std::uint32_t pos = space_.position_index(sphere, i, j);
        if (!space_.position_enabled(pos)) continue;
        if (detail::cone_and_range(space_.position(pos), target.position_m, target.normal, cos_breakdown_,
                                   settings_.min_range_m, settings_.max_range_m) >= 0.0)
          out.push_back(pos);
      }
    }
  }
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

// Phase 2's work unit, phi column j of sphere s: clears its positions' counters, then adds every
// target's rays from the positions of its cap there that pass the exact test and are not occluded,
// at each orientation whose gaze cone holds the ray.
void NbvSearch::count_unit(int s, int j, std::span<const SearchTarget> targets, const Interval* caps,
                           const OcclusionGrid* grid, std::uint32_t* counts, Tally& L) const {
  const int S = space_.sphere_count(), np = space_.n_phi();
  const std::uint32_t no = space_.orientation_count();
  const float* ax = space_.axis_x().data();
  const float* ay = space_.axis_y().data();
  const float* az = space_.axis_z().data();
  const float cos_fov = cos_half_fov_;
  const double clearance = settings_.occlusion.target_clearance_m;
  for (int i = 0; i < space_.n_theta(); ++i) {  // each unit clears its own counters (in cache, in parallel)
    std::uint32_t* c = counts + std::size_t{space_.position_index(s, i, j)} * no;
    std::fill(c, c + no, 0U);
  }
  for (std::size_t t = 0; t < targets.size(); ++t) {
    const SearchTarget& tg = targets[t];
    const Interval* iv = caps + ((t * static_cast<std::size_t>(S) + static_cast<std::size_t>(s)) *
                                     static_cast<std::size_t>(np) + static_cast<std::size_t>(j)) *
                                    kIntervalsPerColumn;
    for (int q = 0; q < kIntervalsPerColumn; ++q) {
      for (int i = iv[q].lo; i <= iv[q].hi; ++i) {
        const std::uint32_t pos = space_.position_index(s, i, j);
        if (!space_.position_enabled(pos)) continue;
        const Eigen::Vector3d& p = space_.position(pos);
        const double dist = detail::cone_and_range(p, tg.position_m, tg.normal, cos_breakdown_,
                                                   settings_.min_range_m, settings_.max_range_m);
        if (dist < 0.0) continue;
        ++L.cap_positions;
        if (grid != nullptr && dist > clearance) {
          ++L.rays;
          if (grid->blocked(detail::ray_start(p, tg.position_m, dist, clearance), p)) {
            ++L.occluded;
            continue;  // the whole orientation sub-space of this position is dropped
          }
        }
        const detail::Dir u = detail::ranging_direction(p, tg.position_m, dist);
        const std::uint32_t bin = direction_bin(u.x, u.y, u.z);
        std::uint32_t* cnt = counts + std::size_t{pos} * no;
        std::uint32_t added = 0;
        for (std::uint32_t rr = bin_offsets_[bin]; rr < bin_offsets_[bin + 1]; ++rr) {
          const std::uint32_t o0 = run_start_[rr], o1 = o0 + run_length_[rr];
          L.tests += o1 - o0;
          for (std::uint32_t o = o0; o < o1; ++o) {
            const std::uint32_t hit = detail::in_gaze(ax[o], ay[o], az[o], u, cos_fov) ? 1U : 0U;
            cnt[o] += hit;
            added += hit;
          }
        }
        L.increments += added;
      }
    }
  }
}

Expected<SearchStats> NbvSearch::run(std::span<const SearchTarget> targets_in, const OcclusionGrid* grid,
                                     std::vector<std::uint32_t>& counts) const {
  const auto t_start = Clock::now();
  auto clean = sanitize(targets_in);
  if (!clean) return std::unexpected(clean.error());
  const std::vector<SearchTarget>& targets = *clean;
  SearchStats stats;
  stats.targets = targets.size();
  if (targets.empty()) {
    counts.assign(space_.size(), 0);
    stats.total_ms = ms_since(t_start);
    return stats;
  }
  const int S = space_.sphere_count(), np = space_.n_phi();
  const int threads = thread_count(settings_.threads);

  counts.resize(space_.size());  // cleared per work unit below

  // Phase 1: caps of every target on every sphere.
  const auto t_caps = Clock::now();
  std::vector<Interval> caps(targets.size() * static_cast<std::size_t>(S) * static_cast<std::size_t>(np) *
                             kIntervalsPerColumn);
  parallel_for(threads, targets.size(), [&](int, std::size_t t) {
    for (int s = 0; s < S; ++s)
      fill_cap(targets[t], s, caps.data() + (t * static_cast<std::size_t>(S) + static_cast<std::size_t>(s)) *
                                                static_cast<std::size_t>(np) * kIntervalsPerColumn);
  });
  stats.caps_ms = ms_since(t_caps);

  // Phase 2: one work unit per (sphere, phi column); a unit owns the counters of its positions,
  // so workers never write the same counter.
  const auto t_count = Clock::now();
  std::vector<Tally> local(static_cast<std::size_t>(threads));
  const std::size_t units = static_cast<std::size_t>(S) * static_cast<std::size_t>(np);
  parallel_for(threads, units, [&](int worker, std::size_t unit) {
    count_unit(static_cast<int>(unit / static_cast<std::size_t>(np)), static_cast<int>(unit % static_cast<std::size_t>(np)),
               targets, caps.data(), grid, counts.data(), local[static_cast<std::size_t>(worker)]);
  });
  stats.count_ms = ms_since(t_count);
  for (const Tally& L : local) {
    stats.cap_positions += L.cap_positions;
    stats.occlusion_rays += L.rays;
    stats.occluded += L.occluded;
    stats.increments += L.increments;
    stats.orientation_tests += L.tests;
  }
  stats.total_ms = ms_since(t_start);
  return stats;
}

std::vector<std::uint32_t> NbvSearch::brute_force(std::span<const SearchTarget> targets_in,
                                                  std::span<const std::uint32_t> viewpoints,
                                                  const SegmentBlocked& blocked) const {
  std::vector<std::uint32_t> out(viewpoints.size(), 0);
  auto clean = sanitize(targets_in);
  if (!clean) return out;
  const std::uint32_t no = space_.orientation_count();
  const double clearance = settings_.occlusion.target_clearance_m;
  for (std::size_t v = 0; v < viewpoints.size(); ++v) {
    const std::uint32_t pos = viewpoints[v] / no, o = viewpoints[v] % no;
    if (!space_.position_enabled(pos)) continue;
    const Eigen::Vector3d& p = space_.position(pos);
    const float ax = space_.axis_x()[o], ay = space_.axis_y()[o], az = space_.axis_z()[o];
    std::uint32_t n = 0;
    for (const SearchTarget& tg : *clean) {
      const double dist = detail::cone_and_range(p, tg.position_m, tg.normal, cos_breakdown_, settings_.min_range_m,
                                                 settings_.max_range_m);
      if (dist < 0.0) continue;
      if (!detail::in_gaze(ax, ay, az, detail::ranging_direction(p, tg.position_m, dist), cos_half_fov_)) continue;
      // the ray from the viewpoint to the target, stopping `clearance` short of it
      if (blocked && dist > clearance && blocked(p, detail::ray_start(p, tg.position_m, dist, clearance))) continue;
      ++n;
    }
    out[v] = n;
  }
  return out;
}

}  // namespace vantage::nbv
