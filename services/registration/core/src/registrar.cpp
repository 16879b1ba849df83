#include "vantage/registration/registrar.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <unordered_map>

#include <Eigen/Cholesky>
#include <fmt/format.h>

#include "vantage/sensor_model/range_image.hpp"

namespace vantage::registration {

namespace {

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

bool finite_rigid(const Eigen::Isometry3d& T) {
  if (!T.matrix().allFinite()) return false;
  const Eigen::Matrix3d R = T.linear();
  return (R.transpose() * R - Eigen::Matrix3d::Identity()).norm() < 1e-6 && R.determinant() > 0.0;
}

// Centroid per voxel, in input order of first appearance (deterministic).
std::vector<Eigen::Vector3f> downsample(std::span<const Eigen::Vector3f> pts, double voxel_m) {
  if (voxel_m <= 0.0) return {pts.begin(), pts.end()};
  std::unordered_map<std::uint64_t, std::uint32_t> cells;
  cells.reserve(pts.size());
  std::vector<Eigen::Vector3d> sums;
  std::vector<std::uint32_t> counts;
  const double inv = 1.0 / voxel_m;
  for (const auto& p : pts) {
    const Eigen::Vector3d c = (p.cast<double>() * inv).array().floor();
    // 21 bits per axis around the origin: +-1 M voxels, ample for a scan.
    const auto key = (static_cast<std::uint64_t>(static_cast<std::int64_t>(c.x()) & 0x1FFFFF) << 42) |
                     (static_cast<std::uint64_t>(static_cast<std::int64_t>(c.y()) & 0x1FFFFF) << 21) |
                     static_cast<std::uint64_t>(static_cast<std::int64_t>(c.z()) & 0x1FFFFF);
    auto [it, inserted] = cells.try_emplace(key, static_cast<std::uint32_t>(sums.size()));
    if (inserted) {
      sums.emplace_back(Eigen::Vector3d::Zero());
      counts.push_back(0);
    }
    sums[it->second] += p.cast<double>();
    counts[it->second] += 1;
  }
  std::vector<Eigen::Vector3f> out(sums.size());
  for (std::size_t i = 0; i < sums.size(); ++i) out[i] = (sums[i] / counts[i]).cast<float>();
  return out;
}

}  // namespace

std::string_view to_string(ScanStatus status) {
  switch (status) {
    case ScanStatus::kModelInitialised: return "model_initialised";
    case ScanStatus::kRegistered: return "registered";
    case ScanStatus::kFusedAtReported: return "fused_at_reported";
    case ScanStatus::kHeldBack: return "held_back";
    case ScanStatus::kDiscarded: return "discarded";
  }
  return "unknown";
}

std::string_view to_string(FailureReason reason) {
  switch (reason) {
    case FailureReason::kNone: return "none";
    case FailureReason::kInvalidInput: return "invalid_input";
    case FailureReason::kTooFewPoints: return "too_few_points";
    case FailureReason::kLowOverlap: return "low_overlap";
    case FailureReason::kDegenerate: return "degenerate";
    case FailureReason::kHighRmse: return "high_rmse";
    case FailureReason::kCorrectionTooLarge: return "correction_too_large";
  }
  return "unknown";
}

std::string_view to_string(FailurePolicy policy) {
  switch (policy) {
    case FailurePolicy::kFuseAtReported: return "fuse_at_reported";
    case FailurePolicy::kHoldBack: return "hold_back";
    case FailurePolicy::kDiscard: return "discard";
  }
  return "unknown";
}

Expected<void> RegistrarSettings::validate() const {
  if (auto ok = model.validate(); !ok) return ok;
  const auto bad = [](std::string_view what) { return fail(ErrorCode::kInvalidArgument, std::string(what)); };
  if (!(source_voxel_m >= 0.0 && source_voxel_m <= 0.05)) return bad("source_voxel_m must be in [0, 0.05]");
  if (!(roi_margin_m >= 0.0 && roi_margin_m <= 0.5)) return bad("roi_margin_m must be in [0, 0.5]");
  if (min_points < 10) return bad("min_points must be >= 10");
  if (!(min_overlap >= 0.0 && min_overlap <= 1.0)) return bad("min_overlap must be in [0, 1]");
  if (!(min_degeneracy_ratio >= 0.0 && min_degeneracy_ratio < 1.0)) return bad("min_degeneracy_ratio must be in [0, 1)");
  if (!(max_rmse_m > 0.0)) return bad("max_rmse_m must be > 0");
  if (!(max_correction_m > 0.0) || !(max_correction_rad > 0.0)) return bad("max_correction_m/_rad must be > 0");
  if (icp.max_iterations < 1 || icp.anneal_iterations < 1 || icp.threads < 1)
    return bad("icp.max_iterations, anneal_iterations, threads must be >= 1");
  if (!(icp.max_correspondence_final_m > 0.0 && icp.max_correspondence_start_m >= icp.max_correspondence_final_m))
    return bad("icp correspondence gates: need 0 < final <= start");
  if (!(icp.robust_scale_m > 0.0)) return bad("icp.robust_scale_m must be > 0");
  return {};
}

std::size_t drop_robot_points(ScanInput& scan, std::span<const kinematics::Sphere> robot) {
  if (robot.empty()) return 0;
  const Eigen::Isometry3d& T = scan.T_world_sensor_reported;
  const std::size_t before = scan.points_sensor.size();
  std::erase_if(scan.points_sensor, [&](const Eigen::Vector3f& p) {
    const Eigen::Vector3d w = T * p.cast<double>();
    return std::any_of(robot.begin(), robot.end(),
                       [&](const kinematics::Sphere& s) { return (w - s.center_m).squaredNorm() <= s.radius_m * s.radius_m; });
  });
  return before - scan.points_sensor.size();
}

ScanInput scan_from_image(const sensor_model::RangeImage& image, const sensor_model::RayTable& rays,
                          const ImageFilterSettings& filter) {
  ScanInput scan;
  scan.sequence = image.sequence;
  scan.stamp_s = image.stamp_s;
  scan.T_world_sensor_reported = image.T_world_sensor;
  const int W = image.spec.width, H = image.spec.height;
  if (filter.half_window <= 0) {
    const auto pts = sensor_model::to_points(image, rays, /*in_sensor_frame=*/true);
    scan.points_sensor.reserve(pts.size());
    for (const auto& sp : pts) scan.points_sensor.push_back(sp.point);
    return scan;
  }
  const int k = filter.half_window;
  const int window = (2 * k + 1) * (2 * k + 1);
  const int min_valid = std::max(1, static_cast<int>(std::ceil(filter.min_valid_fraction * window)));
  const float step = static_cast<float>(filter.max_range_step_m);
  scan.points_sensor.reserve(static_cast<std::size_t>(W * H / 4));
  for (int v = 0; v < H; ++v) {
    for (int u = 0; u < W; ++u) {
      const int idx = v * W + u;
      const float r0 = image.ranges_m[static_cast<std::size_t>(idx)];
      if (!std::isfinite(r0) || !rays.in_cone(idx)) continue;
      // Least-squares plane r = c0 + c1 du + c2 dv over the same-surface neighbours, evaluated at
      // the pixel: unbiased on slopes and where the window is cut by an edge, unlike a mean.
      Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
      Eigen::Vector3d b = Eigen::Vector3d::Zero();
      int n = 0;
      for (int dv = -k; dv <= k; ++dv) {
        const int vv = v + dv;
        if (vv < 0 || vv >= H) continue;
        for (int du = -k; du <= k; ++du) {
          const int uu = u + du;
          if (uu < 0 || uu >= W) continue;
          const float r = image.ranges_m[static_cast<std::size_t>(vv * W + uu)];
          if (std::isfinite(r) && std::abs(r - r0) <= step) {
            const Eigen::Vector3d x(1.0, du, dv);
            A.noalias() += x * x.transpose();
            b.noalias() += static_cast<double>(r - r0) * x;
            ++n;
          }
        }
      }
      if (n < min_valid) continue;
      const Eigen::Vector3d c = A.ldlt().solve(b);
      if (!c.allFinite() || std::abs(c(0)) > filter.max_range_step_m) continue;
      scan.points_sensor.push_back(rays.dir(idx) * (r0 + static_cast<float>(c(0))));
    }
  }
  return scan;
}

struct Registrar::Prepared {
  std::vector<Eigen::Vector3f> roi_sensor;     // inside the ROI at the reported pose: fused
  std::vector<Eigen::Vector3f> source_sensor;  // inside the grown ROI, downsampled: registered
  bool valid = true;
};

Registrar::Registrar(const RegistrarSettings& settings) : settings_(settings), model_(settings.model) {
  if (auto ok = settings_.validate(); !ok) throw ConfigError("registration settings: " + ok.error().message);
}

Registrar::Prepared Registrar::prepare(const ScanInput& scan) const {
  Prepared prep;
  if (!finite_rigid(scan.T_world_sensor_reported)) {
    prep.valid = false;
    return prep;
  }
  const Aabb grown = settings_.model.roi.grown(settings_.roi_margin_m);
  std::vector<Eigen::Vector3f> near;
  near.reserve(scan.points_sensor.size());
  for (const auto& p : scan.points_sensor) {
    if (!p.allFinite()) continue;
    const Eigen::Vector3d w = scan.T_world_sensor_reported * p.cast<double>();
    if (!grown.contains(w)) continue;
    near.push_back(p);
    if (settings_.model.roi.contains(w)) prep.roi_sensor.push_back(p);
  }
  prep.source_sensor = downsample(near, settings_.source_voxel_m);
  return prep;
}

void Registrar::fuse(const Prepared& prep, const Eigen::Isometry3d& T, ScanResult& result,
                     std::vector<ModelUpdate>& updates) {
  const auto t0 = std::chrono::steady_clock::now();
  std::vector<Eigen::Vector3f> world(prep.roi_sensor.size());
  const Eigen::Matrix3f R = T.rotation().cast<float>();
  const Eigen::Vector3f t = T.translation().cast<float>();
  for (std::size_t i = 0; i < world.size(); ++i) world[i] = R * prep.roi_sensor[i] + t;
  const ModelUpdate& update = model_.fuse(world, T.translation());
  updates.push_back(update);
  result.points_fused = world.size();
  result.model_version = model_.version();
  result.fuse_s = seconds_since(t0);
}

namespace {

/// Why a registration is refused, in the order the checks are made (none: r.reason stays kNone):
/// too little overlap, a degenerate direction (unless held), a high RMSE, a correction too large.
void judge(const IcpResult& icp, const RegistrarSettings& S, ScanResult& r) {
  if (icp.overlap < S.min_overlap) {
    r.reason = FailureReason::kLowOverlap;
    r.reason_text = fmt::format("overlap {:.3f} below {:.3f} ({} of {} points within {:.1f} mm)", icp.overlap,
                                S.min_overlap, icp.inliers, icp.source_points, 1e3 * S.icp.max_correspondence_final_m);
  } else if (!S.hold_degenerate_directions && icp.degeneracy_ratio < S.min_degeneracy_ratio) {
    const auto& d = icp.weakest_direction;
    r.reason = FailureReason::kDegenerate;
    r.reason_text = fmt::format(
        "degenerate: Hessian eigenvalue ratio {:.2e} below {:.2e}; weakest direction rot [{:.2f} {:.2f} {:.2f}] "
        "trans [{:.2f} {:.2f} {:.2f}]",
        icp.degeneracy_ratio, S.min_degeneracy_ratio, d(0), d(1), d(2), d(3), d(4), d(5));
  } else if (icp.rmse_m > S.max_rmse_m) {
    r.reason = FailureReason::kHighRmse;
    r.reason_text = fmt::format("inlier RMSE {:.2f} mm above {:.2f} mm", 1e3 * icp.rmse_m, 1e3 * S.max_rmse_m);
  } else if (r.correction_m > S.max_correction_m || r.correction_rad > S.max_correction_rad) {
    r.reason = FailureReason::kCorrectionTooLarge;
    r.reason_text = fmt::format("correction {:.1f} mm / {:.2f} deg exceeds {:.1f} mm / {:.2f} deg", 1e3 * r.correction_m,
                                r.correction_rad * 180.0 / M_PI, 1e3 * S.max_correction_m,
                                S.max_correction_rad * 180.0 / M_PI);
  }
}

}  // namespace

ScanResult Registrar::attempt(const ScanInput& scan, bool retry, FailurePolicy on_failure,
                              std::vector<ModelUpdate>& updates, bool& fused) {
  const auto t0 = std::chrono::steady_clock::now();
  fused = false;
  ScanResult r;
  r.sequence = scan.sequence;
  r.stamp_s = scan.stamp_s;
  r.retried = retry;
  r.T_world_sensor = scan.T_world_sensor_reported;
  r.T_world_sensor_reported = scan.T_world_sensor_reported;
  r.model_version = model_.version();

  const Prepared prep = prepare(scan);
  r.points_in_roi = prep.roi_sensor.size();
  if (!prep.valid) {
    r.status = ScanStatus::kDiscarded;
    r.reason = FailureReason::kInvalidInput;
    r.reason_text = "reported pose is not a finite rigid transform";
    return r;
  }
  if (prep.roi_sensor.size() < settings_.min_points) {
    // Nothing to register or fuse; holding it back would not help either.
    r.status = ScanStatus::kDiscarded;
    r.reason = FailureReason::kTooFewPoints;
    r.reason_text = fmt::format("{} points inside the ROI, need {}", prep.roi_sensor.size(), settings_.min_points);
    r.register_s = seconds_since(t0);
    return r;
  }
  if (model_.empty()) {
    r.register_s = seconds_since(t0);
    fuse(prep, scan.T_world_sensor_reported, r, updates);
    r.status = ScanStatus::kModelInitialised;
    fused = true;
    return r;
  }

  IcpSettings icp_settings = settings_.icp;
  if (settings_.hold_degenerate_directions) icp_settings.constrain_below_ratio = settings_.min_degeneracy_ratio;
  const IcpResult icp = align_point_to_plane(model_, prep.source_sensor, scan.T_world_sensor_reported, icp_settings);
  r.register_s = seconds_since(t0);
  r.rmse_m = icp.rmse_m;
  r.overlap = icp.overlap;
  r.degeneracy_ratio = icp.degeneracy_ratio;
  r.held_directions = icp.held_directions;
  r.iterations = icp.iterations;
  r.correction_m = (icp.T_world_sensor.translation() - scan.T_world_sensor_reported.translation()).norm();
  r.correction_rad =
      Eigen::AngleAxisd(scan.T_world_sensor_reported.rotation().transpose() * icp.T_world_sensor.rotation()).angle();

  judge(icp, settings_, r);

  if (r.reason == FailureReason::kNone) {
    r.status = ScanStatus::kRegistered;
    if (icp.held_directions > 0)
      r.reason_text = fmt::format("{} weak direction{} kept at the reported pose (Hessian eigenvalue ratio {:.2e})",
                                  icp.held_directions, icp.held_directions > 1 ? "s" : "", icp.degeneracy_ratio);
    r.T_world_sensor = icp.T_world_sensor;
    fuse(prep, icp.T_world_sensor, r, updates);
    fused = true;
    return r;
  }
  switch (on_failure) {
    case FailurePolicy::kFuseAtReported:
      r.status = ScanStatus::kFusedAtReported;
      fuse(prep, scan.T_world_sensor_reported, r, updates);
      fused = true;
      break;
    case FailurePolicy::kHoldBack: r.status = ScanStatus::kHeldBack; break;
    case FailurePolicy::kDiscard: r.status = ScanStatus::kDiscarded; break;
  }
  return r;
}

ProcessOutcome Registrar::process(const ScanInput& scan) {
  ProcessOutcome out;
  bool fused = false;
  out.scan = attempt(scan, /*retry=*/false, settings_.on_failure, out.updates, fused);
  for (auto& h : held_) ++h.waited;
  if (out.scan.status == ScanStatus::kHeldBack) {
    held_.push_back({scan, 0, out.scan.reason});
    if (held_.size() > settings_.max_held_back) {
      const ScanInput& oldest = held_.front().scan;
      ScanResult dropped;
      dropped.sequence = oldest.sequence;
      dropped.stamp_s = oldest.stamp_s;
      dropped.retried = true;
      dropped.status = ScanStatus::kDiscarded;
      dropped.reason = FailureReason::kLowOverlap;
      dropped.reason_text = "held-back queue full: oldest scan discarded";
      dropped.T_world_sensor = dropped.T_world_sensor_reported = oldest.T_world_sensor_reported;
      dropped.model_version = model_.version();
      out.retried.push_back(std::move(dropped));
      held_.pop_front();
    }
  }
  retry_held(fused, out);
  // The last resort: a scan refused for low overlap over fuse_held_after_scans scans is fused where
  // the arm says it was, oldest first, and the rest are retried against the grown model.
  const auto overdue = [&](const Held& h) {
    return h.reason == FailureReason::kLowOverlap && h.waited >= settings_.fuse_held_after_scans;
  };
  while (settings_.fuse_held_after_scans > 0) {
    const auto it = std::find_if(held_.begin(), held_.end(), overdue);
    if (it == held_.end()) break;
    const Held h = std::move(*it);
    held_.erase(it);
    bool this_fused = false;
    ScanResult rr = attempt(h.scan, /*retry=*/true, FailurePolicy::kFuseAtReported, out.updates, this_fused);
    if (rr.status == ScanStatus::kFusedAtReported)
      rr.reason_text += fmt::format("; still refused after {} scans: fused at the reported pose", h.waited);
    out.retried.push_back(std::move(rr));
    retry_held(this_fused, out);
  }
  return out;
}

void Registrar::retry_held(bool fused, ProcessOutcome& out) {
  // A grown model may now overlap scans that were held back: retry until none succeeds.
  while (fused && !held_.empty()) {
    fused = false;
    for (auto it = held_.begin(); it != held_.end(); ++it) {
      bool this_fused = false;
      ScanResult rr = attempt(it->scan, /*retry=*/true, settings_.on_failure, out.updates, this_fused);
      if (rr.status == ScanStatus::kHeldBack) {  // still refused: keep waiting
        it->reason = rr.reason;
        continue;
      }
      out.retried.push_back(std::move(rr));
      held_.erase(it);
      fused = this_fused;
      break;
    }
  }
}

}  // namespace vantage::registration
