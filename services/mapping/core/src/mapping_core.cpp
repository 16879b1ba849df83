#include "vantage/mapping/mapping_core.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>

#include "vantage/config/yaml.hpp"
#include "vantage/map/octomap_io.hpp"

namespace vantage::mapping {
namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

}  // namespace

void StageTiming::add(double s) {
  last_s = s;
  sum_s += s;
  max_s = std::max(max_s, s);
  ++count;
}

MappingSettings MappingSettings::from_yaml(const config::Node& node) {
  node.expect_keys({"max_range_m", "clear_no_return", "bundle_width_voxels", "dedup_endpoints", "max_origin_outside_m", "threads",
                    "prob_hit", "prob_miss", "clamp_min_prob", "clamp_max_prob", "occupied_prob", "self_filter_padding_m", "seed_padding_m", "seed_arm_padding_m", "base_sweep_padding_m",
                    "use_registered_pose", "registered_pose_timeout_s", "snapshot_every_scans", "snapshot_period_s", "delta_zstd",
                    "seed_start_free", "seed_base_sweep", "final_map"});
  MappingSettings s;
  auto& in = s.integrator;
  in.max_range_m = node.get_or("max_range_m", in.max_range_m, 0.01, 100.0);
  in.clear_no_return = node.get_or("clear_no_return", in.clear_no_return);
  in.bundle_width_voxels = node.get_or("bundle_width_voxels", in.bundle_width_voxels, 0.0, 8.0);
  in.dedup_endpoints = node.get_or("dedup_endpoints", in.dedup_endpoints);
  in.max_origin_outside_m = node.get_or("max_origin_outside_m", in.max_origin_outside_m, 0.0, 100.0);
  if (node.has("threads")) in.threads = node["threads"].as_int(1, 2);
  auto& lo = s.log_odds;
  lo.prob_hit = node.get_or("prob_hit", lo.prob_hit, 0.5001, 0.9999);
  lo.prob_miss = node.get_or("prob_miss", lo.prob_miss, 0.0001, 0.4999);
  lo.clamp_min_prob = node.get_or("clamp_min_prob", lo.clamp_min_prob, 0.01, 0.99);
  lo.clamp_max_prob = node.get_or("clamp_max_prob", lo.clamp_max_prob, 0.01, 0.99);
  lo.occupied_prob = node.get_or("occupied_prob", lo.occupied_prob, 0.01, 0.99);
  if (auto ok = lo.validate(); !ok) node.fail(ok.error().message);
  s.self_filter_padding_m = node.get_or("self_filter_padding_m", s.self_filter_padding_m, 0.0, 0.5);
  s.seed_padding_m = node.get_or("seed_padding_m", s.seed_padding_m, 0.0, 0.5);
  s.seed_arm_padding_m = node.get_or("seed_arm_padding_m", s.seed_arm_padding_m, 0.0, 0.5);
  s.base_sweep_padding_m = node.get_or("base_sweep_padding_m", s.base_sweep_padding_m, 0.0, 0.5);
  s.use_registered_pose = node.get_or("use_registered_pose", s.use_registered_pose);
  s.registered_pose_timeout_s = node.get_or("registered_pose_timeout_s", s.registered_pose_timeout_s, 0.0, 600.0);
  if (node.has("snapshot_every_scans")) s.snapshot_every_scans = node["snapshot_every_scans"].as_int(0, 1000000);
  s.snapshot_period_s = node.get_or("snapshot_period_s", s.snapshot_period_s, 0.0, 1e6);
  s.delta_zstd = node.get_or("delta_zstd", s.delta_zstd);
  s.seed_start_free = node.get_or("seed_start_free", s.seed_start_free);
  s.seed_base_sweep = node.get_or("seed_base_sweep", s.seed_base_sweep);
  if (node.has("final_map")) {
    const auto n = node["final_map"];
    s.final_map = n.as_string().empty() ? std::filesystem::path() : n.as_path();
    const auto ext = s.final_map.extension().string();
    if (!s.final_map.empty() && ext != ".bt" && ext != ".ot") n.fail("final_map must end in .bt or .ot");
  }
  return s;
}

MappingCore::MappingCore(const map::GridSpec& grid, const MappingSettings& settings, RobotSpheresFn robot_spheres)
    : settings_(settings), map_(grid, settings.log_odds), integrator_(settings.integrator), robot_spheres_(std::move(robot_spheres)) {}

void MappingCore::set_initial_version(std::uint64_t version) {
  if (map_.version() != snapshot_version_ || scans_since_snapshot_ != 0 || last_sequence_ || seeded_)
    throw std::logic_error("set_initial_version after the first update");
  map_.set_version(version);
  snapshot_version_ = version;
}

Expected<UpdateOutcome> MappingCore::seed_free(const kinematics::Joints& joints_rad, std::span<const map::Sphere> extra,
                                               const std::optional<map::ScanIntegrator::HalfSpace>& above) {
  if (!robot_spheres_) return fail(ErrorCode::kFailed, "seed_free: no robot model");
  for (const double q : joints_rad)
    if (!std::isfinite(q)) return fail(ErrorCode::kInvalidArgument, "seed_free: non-finite joint value");
  spheres_.clear();
  robot_spheres_(joints_rad, spheres_);
  for (auto& sphere : spheres_) sphere.radius_m += settings_.seed_padding_m;
  spheres_.insert(spheres_.end(), extra.begin(), extra.end());
  const auto t0 = Clock::now();
  auto r = integrator_.seed_free(map_, spheres_, above);  // rejects non-finite or negative spheres
  if (!r) return std::unexpected(r.error());
  UpdateOutcome out;
  out.base_version = r->delta.base_version;
  out.new_version = r->delta.new_version;
  out.change_count = r->delta.changes.size();
  out.stats = r->stats;
  out.encoded = map::encode(r->delta, map::EncodeOptions{settings_.delta_zstd, 1});
  out.encode_ms = seconds_since(t0) * 1e3 - r->stats.total_ms;
  seeded_ = true;
  ++scans_since_snapshot_;
  return out;
}

Expected<UpdateOutcome> MappingCore::integrate(const sensor_model::RangeImage& image, const std::optional<geometry::Pose>& corrected) {
  auto reject = [&](Error e) -> Expected<UpdateOutcome> {
    ++rejected_;
    return std::unexpected(std::move(e));
  };
  if (last_sequence_ && image.sequence == *last_sequence_)
    return reject(Error{ErrorCode::kInvalidArgument, fmt::format("scan {} already integrated", image.sequence)});
  for (const double q : image.joints_rad)
    if (!std::isfinite(q)) return reject(Error{ErrorCode::kInvalidArgument, fmt::format("scan {}: non-finite joint value", image.sequence)});
  const auto t0 = Clock::now();
  spheres_.clear();
  if (robot_spheres_) robot_spheres_(image.joints_rad, spheres_);
  spheres_.insert(spheres_.end(), fixed_robot_.begin(), fixed_robot_.end());
  for (auto& s : spheres_) s.radius_m += settings_.self_filter_padding_m;
  const geometry::Pose& pose = corrected ? *corrected : image.T_world_sensor;
  auto r = integrator_.integrate(map_, image, pose, spheres_);
  if (!r) return reject(r.error());
  const auto t_enc = Clock::now();
  UpdateOutcome out;
  out.sequence = image.sequence;
  out.base_version = r->delta.base_version;
  out.new_version = r->delta.new_version;
  out.change_count = r->delta.changes.size();
  out.stats = r->stats;
  out.encoded = map::encode(r->delta, map::EncodeOptions{settings_.delta_zstd, 1});
  out.encode_ms = seconds_since(t_enc) * 1e3;
  out.pose_corrected = corrected.has_value();
  integrate_timing_.add(seconds_since(t0));
  last_sequence_ = image.sequence;
  ++scans_since_snapshot_;
  return out;
}

Expected<std::size_t> MappingCore::replay(const JournalContents& journal) {
  for (std::size_t i = 0; i < journal.scans.size(); ++i) {
    const auto& scan = journal.scans[i];
    last_sequence_.reset();  // a scan taken again after a restart repeats its sequence
    if (auto r = integrate(scan.image, scan.corrected); !r)
      return fail(r.error().code, fmt::format("journal scan {} of {} (sequence {}): {}", i + 1, journal.scans.size(),
                                              scan.image.sequence, r.error().message));
  }
  last_sequence_.reset();
  return journal.scans.size();
}

std::vector<std::uint8_t> MappingCore::snapshot() {
  const auto t0 = Clock::now();
  auto bytes = map_.occupancy().encode_snapshot();
  snapshot_timing_.add(seconds_since(t0));
  return bytes;
}

bool MappingCore::snapshot_due(double now_s) const {
  if (map_.version() == snapshot_version_ && last_snapshot_s_ > -1e299) return false;  // nothing new since the last one
  if (settings_.snapshot_every_scans > 0 && scans_since_snapshot_ >= settings_.snapshot_every_scans) return true;
  if (settings_.snapshot_period_s > 0 && scans_since_snapshot_ > 0 && now_s - last_snapshot_s_ >= settings_.snapshot_period_s) return true;
  return false;
}

void MappingCore::mark_snapshot_published(double now_s) {
  last_snapshot_s_ = now_s;
  snapshot_version_ = map_.version();
  scans_since_snapshot_ = 0;
}

Expected<void> MappingCore::write_map(const std::filesystem::path& file) const { return map::write_octomap(map_, file); }

PoseSync::PoseSync(bool wait_for_correction, double timeout_s, std::size_t max_pending)
    : wait_(wait_for_correction), timeout_s_(timeout_s), max_pending_(std::max<std::size_t>(1, max_pending)) {}

void PoseSync::add_image(sensor_model::RangeImage image, double now_s) {
  pending_.push_back(Pending{std::move(image), now_s});
  while (pending_.size() > max_pending_) {
    pending_.pop_front();
    ++dropped_;
  }
}

void PoseSync::add_correction(std::uint64_t sequence, std::optional<geometry::Pose> pose, double now_s) {
  corrections_.push_back(Correction{sequence, std::move(pose), now_s});
  while (corrections_.size() > 4 * max_pending_) corrections_.pop_front();
}

std::vector<PoseSync::Ready> PoseSync::pop_ready(double now_s) {
  std::vector<Ready> out;
  // In arrival order: a scan waits for its own correction, later scans wait behind it.
  while (!pending_.empty()) {
    Pending& p = pending_.front();
    if (!wait_) {
      out.push_back(Ready{std::move(p.image), std::nullopt, false});
      pending_.pop_front();
      continue;
    }
    const auto it = std::find_if(corrections_.begin(), corrections_.end(), [&](const Correction& c) { return c.sequence == p.image.sequence; });
    if (it != corrections_.end()) {
      out.push_back(Ready{std::move(p.image), it->pose, false});
      corrections_.erase(it);
      pending_.pop_front();
      continue;
    }
    if (now_s - p.arrived_s >= timeout_s_) {
      out.push_back(Ready{std::move(p.image), std::nullopt, true});
      pending_.pop_front();
      continue;
    }
    break;
  }
  return out;
}

}  // namespace vantage::mapping
