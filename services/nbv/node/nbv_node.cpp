#include "nbv_node.hpp"

#include "vantage/nbv/coverage.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <unordered_set>

#include <fmt/format.h>

#include "convert.hpp"
#include "vantage/config/yaml.hpp"
#include "vantage/dds/convert.hpp"
#include "vantage/dds/status_names.hpp"
#include "vantage/logging/log.hpp"
#include "vantage/robot/robot.hpp"

namespace vantage::nbv_node {
namespace {

using Clock = std::chrono::steady_clock;

map::GridSpec grid_of(const scene::Workspace& ws) {
  map::GridSpec g;
  g.origin_m = ws.origin_m;
  g.voxel_m = ws.voxel_m;
  g.dims = ws.dims();
  return g;
}

bool same_grid(const msg::GridSpec& m, const map::GridSpec& g) {
  return std::fabs(m.origin_m().x() - g.origin_m.x()) < 1e-9 && std::fabs(m.origin_m().y() - g.origin_m.y()) < 1e-9 &&
         std::fabs(m.origin_m().z() - g.origin_m.z()) < 1e-9 && std::fabs(m.voxel_m() - g.voxel_m) < 1e-12 &&
         static_cast<int>(m.dims()[0]) == g.dims.x() && static_cast<int>(m.dims()[1]) == g.dims.y() &&
         static_cast<int>(m.dims()[2]) == g.dims.z();
}

Eigen::AlignedBox3d roi_box(const scene::RegionOfInterest& roi) {
  const Eigen::Vector3d h = roi.half_extents_m ? *roi.half_extents_m : Eigen::Vector3d::Constant(roi.radius_m);
  return {roi.center_m - h, roi.center_m + h};
}

}  // namespace

NodeSettings load_settings(const std::filesystem::path& file) {
  NodeSettings s;
  const auto root = config::Node::load_file(file);
  root.expect_keys({"method", "viewpoint_space", "search", "targets", "normals", "selection", "overlap", "baseline",
                    "max_version_wait_s"});
  if (auto m = root.get("method")) {
    auto method = parse_view_method(m->as_string());
    if (!method) m->fail(method.error().message);
    s.planner.method = *method;
  }
  s.max_version_wait_s = root.get_or("max_version_wait_s", s.max_version_wait_s, 0.0, 600.0);
  if (auto v = root.get("viewpoint_space")) {
    v->expect_keys({"radii_m", "position_cells", "orientation_cells"});
    if (auto r = v->get("radii_m")) {
      s.planner.space.radii_m = r->as_doubles();
      for (double x : s.planner.space.radii_m)
        if (!(x > 0.0 && x < 10.0)) r->fail("radii must be in (0, 10) m");
    }
    if (auto p = v->get("position_cells")) {
      if (p->size() != 2) p->fail("expected [theta, phi]");
      s.planner.space.position_theta_cells = p->at(0).as_int(1, 1024);
      s.planner.space.position_phi_cells = p->at(1).as_int(1, 1024);
    }
    if (auto o = v->get("orientation_cells")) {
      if (o->size() != 2) o->fail("expected [theta, phi]");
      s.planner.space.orientation_theta_cells = o->at(0).as_int(1, 255);
      s.planner.space.orientation_phi_cells = o->at(1).as_int(1, 255);
    }
  }
  if (auto v = root.get("search")) {
    v->expect_keys({"unknown_blocks", "target_clearance_m", "threads", "direction_bins", "silhouette_samples"});
    s.planner.search.occlusion.unknown_blocks = v->get_or("unknown_blocks", s.planner.search.occlusion.unknown_blocks);
    s.planner.search.occlusion.target_clearance_m =
        v->get_or("target_clearance_m", s.planner.search.occlusion.target_clearance_m, 0.0, 0.2);
    s.planner.search.threads = v->get_or("threads", s.planner.search.threads);
    s.planner.search.direction_bins = v->get_or("direction_bins", s.planner.search.direction_bins);
    s.planner.search.silhouette_samples = v->get_or("silhouette_samples", s.planner.search.silhouette_samples);
  }
  if (auto v = root.get("targets")) {
    v->expect_keys({"min_jump_m", "relative_jump", "offset_m", "spacing_m", "seen_radius_m", "max_targets", "max_misses",
                    "frontier_max_misses", "near_occluder_m", "silhouette_targets", "silhouette_gap_px"});
    s.targets.min_jump_m = v->get_or("min_jump_m", s.targets.min_jump_m, 1e-4, 1.0);
    s.targets.relative_jump = v->get_or("relative_jump", s.targets.relative_jump, 0.0, 1.0);
    s.targets.offset_m = v->get_or("offset_m", s.targets.offset_m, 1e-4, 0.2);
    s.targets.spacing_m = v->get_or("spacing_m", s.targets.spacing_m, 1e-3, 0.5);
    s.targets.seen_radius_m = v->get_or("seen_radius_m", s.targets.seen_radius_m, 0.0, 0.2);
    s.targets.max_targets = static_cast<std::size_t>(v->get_or("max_targets", static_cast<int>(s.targets.max_targets)));
    s.targets.max_misses = v->get_or("max_misses", s.targets.max_misses);
    s.targets.near_occluder_m = v->get_or("near_occluder_m", s.targets.near_occluder_m, 0.0, 0.2);
    s.targets.frontier_max_misses = v->get_or("frontier_max_misses", s.targets.frontier_max_misses);
    s.targets.silhouette_targets = v->get_or("silhouette_targets", s.targets.silhouette_targets);
    s.targets.silhouette_gap_px = v->get_or("silhouette_gap_px", s.targets.silhouette_gap_px);
  }
  if (auto v = root.get("normals")) {
    v->expect_keys({"radius_m", "min_neighbors"});
    s.planner.normals.radius_m = v->get_or("radius_m", s.planner.normals.radius_m, 1e-3, 0.5);
    s.planner.normals.min_neighbors = v->get_or("min_neighbors", s.planner.normals.min_neighbors);
  }
  if (auto v = root.get("selection")) {
    v->expect_keys({"pool", "max_per_position", "require_overlap", "sensor_clearance_m", "motion_scale_m"});
    s.planner.selection.pool = v->get_or("pool", s.planner.selection.pool);
    s.planner.selection.max_per_position = v->get_or("max_per_position", s.planner.selection.max_per_position);
    s.planner.selection.require_overlap = v->get_or("require_overlap", s.planner.selection.require_overlap);
    s.planner.selection.sensor_clearance_m =
        v->get_or("sensor_clearance_m", s.planner.selection.sensor_clearance_m, 0.0, 0.5);
    s.planner.selection.motion_scale_m = v->get_or("motion_scale_m", s.planner.selection.motion_scale_m, 0.0, 10.0);
  }
  if (auto v = root.get("overlap")) {
    v->expect_keys({"min_fraction", "image_bins", "voxel_m"});
    s.planner.overlap.min_fraction = v->get_or("min_fraction", s.planner.overlap.min_fraction, 0.0, 1.0);
    s.planner.overlap.image_bins = v->get_or("image_bins", s.planner.overlap.image_bins);
    s.planner.overlap.voxel_m = v->get_or("voxel_m", s.planner.overlap.voxel_m, 1e-4, 0.1);
  }
  if (auto v = root.get("baseline")) {
    v->expect_keys({"sample_count", "ray_stride"});
    s.planner.baseline.sample_count = v->get_or("sample_count", s.planner.baseline.sample_count);
    s.planner.baseline.ray_stride = v->get_or("ray_stride", s.planner.baseline.ray_stride);
  }
  if (auto ok = s.targets.validate(); !ok) throw ConfigError(file.string() + ": targets: " + ok.error().message);
  if (auto ok = s.planner.space.validate(); !ok) throw ConfigError(file.string() + ": viewpoint_space: " + ok.error().message);
  return s;
}

NbvNode::NbvNode(dds::Participant& participant, const scene::SceneSetup& setup, const NodeSettings& settings)
    : participant_(participant),
      setup_(setup),
      settings_(settings),
      images_(participant.reader(dds::topics::kRangeImage)),
      registered_(participant.reader(dds::topics::kRegisteredScan)),
      models_(participant.reader(dds::topics::kModelUpdate)),
      deltas_(participant.reader(dds::topics::kMapDelta)),
      snapshots_(participant.reader(dds::topics::kMapSnapshot)),
      requests_(participant.reader(dds::topics::kViewPlanRequest)),
      candidates_(participant.writer(dds::topics::kViewCandidates)),
      status_(participant, std::string(dds::status_names::kNbv), settings.run_id),
      loop_(participant),
      replica_(grid_of(setup.workspace)),
      looks_(settings.targets.frontier_max_misses, settings.targets.near_occluder_m) {
  rays_ = std::make_unique<sensor_model::RayTable>(setup_.sensor.spec);
  if (!setup_.roi.view_radii_m.empty()) settings_.planner.space.radii_m = setup_.roi.view_radii_m;
  targets_ = std::make_unique<nbv::TargetSet>(settings_.targets, roi_box(setup_.roi));
  planner_ = std::make_unique<nbv::NbvPlanner>(setup_.roi.center_m, setup_.sensor.spec, settings_.planner);
  planner_->restrict_positions(setup_.workspace.box());
  if (settings_.reachable_positions_only) {
    // A position from which the arm cannot look at the ROI centre at any roll is never a candidate:
    // the robot's kinematics decide, from its model (the motion planner checks collisions).
    const kinematics::ArmModel arm = robot::make_arm(setup_.robot, setup_.file);
    const std::uint32_t disabled = planner_->restrict_positions([&](const geometry::Pose& T) {
      for (int k = 0; k < 8; ++k) {
        geometry::Pose Tr = T;
        Tr.linear() = T.linear() * Eigen::AngleAxisd(k * std::numbers::pi / 4.0, Eigen::Vector3d::UnitZ()).toRotationMatrix();
        if (arm.inverse(Tr).ok()) return true;
      }
      return false;
    });
    logging::get("nbv")->info("{} viewpoint positions out of the arm's reach disabled ({} enabled)", disabled,
                              planner_->space().enabled_position_count());
  }
  restore_or_start_journal();
  status_.watch(images_);
  status_.watch(registered_);
  status_.watch(models_);
  status_.watch(deltas_);
  status_.watch(snapshots_);
  status_.watch(requests_);
  status_.watch_output(candidates_);
  loop_.on(images_, [this](msg::RangeImage&& m) { on_range_image(std::move(m)); });
  loop_.on(registered_, [this](msg::RegisteredScan&& m) { on_registered(std::move(m)); });
  loop_.on(models_, [this](msg::ModelUpdate&& m) { on_model(std::move(m)); });
  loop_.on(snapshots_, [this](msg::MapSnapshot&& m) { on_snapshot(std::move(m)); });
  loop_.on(deltas_, [this](msg::MapDelta&& m) { on_delta(std::move(m)); });
  loop_.on(requests_, [this](msg::ViewPlanRequest&& m) { on_request(std::move(m)); });
  loop_.every(std::chrono::milliseconds(20), [this] { serve_pending(); }, "pending requests");
  status_.attach(loop_);
}

void NbvNode::run() {
  status_.set_state(msg::kStateReady);
  logging::get("nbv")->info("ready ({} viewpoints, {} enabled positions, method {})", planner_->space().size(),
                            planner_->space().enabled_position_count(), nbv::to_string(settings_.planner.method));
  loop_.run();
  status_.set_state(msg::kStateStopping);
  status_.publish();
}

void NbvNode::on_range_image(msg::RangeImage&& message) {
  auto image = dds::to_range_image(message);
  if (!image) {
    logging::get("nbv")->warn("range image rejected: {}", image.error().describe());
    return;
  }
  images_by_seq_[image->sequence] = std::move(*image);
  while (images_by_seq_.size() > settings_.max_pending_images) images_by_seq_.erase(images_by_seq_.begin());
  process_ready_scans();
}

void NbvNode::on_registered(msg::RegisteredScan&& scan) {
  auto pose = dds::to_pose(scan.T_world_sensor());
  if (!pose) {
    logging::get("nbv")->warn("registered scan {}: {}", scan.header().scan_sequence(), pose.error().describe());
    return;
  }
  if (scan.status() == msg::kRegistrationBadInput) {
    // Refused (e.g. an exploration scan with nothing of the object in it): it gives no targets,
    // so it is done with; a request that names it must not wait for it.
    last_processed_seq_ = std::max(last_processed_seq_, scan.header().scan_sequence());
    images_by_seq_.erase(scan.header().scan_sequence());
    return;
  }
  registered_pose_by_seq_[scan.header().scan_sequence()] = *pose;
  max_registered_model_version_ = std::max(max_registered_model_version_, scan.model_version());
  pending_model_version_[scan.header().scan_sequence()] = scan.model_version();
  process_ready_scans();
  // A registration whose image never comes (lost, or a flood of made-up sequences) must not stay
  // for ever: keep the newest ones.
  while (registered_pose_by_seq_.size() > settings_.max_pending_registrations) {
    const std::uint64_t oldest = registered_pose_by_seq_.begin()->first;
    registered_pose_by_seq_.erase(registered_pose_by_seq_.begin());
    pending_model_version_.erase(oldest);
    status_.count_dropped();
    if (dropped_registrations_.count()) {
      logging::get("nbv")->warn("registered scan {} dropped ({} so far): its range image did not come while {} later "
                                "registrations arrived", oldest, dropped_registrations_.total(),
                                settings_.max_pending_registrations);
    }
  }
}

void NbvNode::process_ready_scans() {
  for (auto it = registered_pose_by_seq_.begin(); it != registered_pose_by_seq_.end();) {
    auto img = images_by_seq_.find(it->first);
    if (img == images_by_seq_.end()) {
      ++it;
      continue;
    }
    // Journal first: a scan in the targets is always in the journal (one journaled but not yet
    // taken in when the process died is taken in at the restart).
    if (journal_) {
      if (auto ok = journal_->append(img->second, it->second); !ok) {
        logging::get("nbv")->error("journal: {}; a restart would lose these targets", ok.error().describe());
        journal_.reset();
      }
    }
    add_to_targets(img->second, it->second);
    targets_model_version_ = std::max(targets_model_version_, pending_model_version_[it->first]);
    pending_model_version_.erase(it->first);
    last_processed_seq_ = std::max(last_processed_seq_, it->first);
    status_.set_last_sequence(it->first);
    status_.count_processed();
    images_by_seq_.erase(img);
    it = registered_pose_by_seq_.erase(it);
  }
}

void NbvNode::add_to_targets(const sensor_model::RangeImage& image, const geometry::Pose& T_world_sensor) {
  // Each image brings its own geometry (a swept line scanner's follows its device: 128x128 for a
  // URG-04LX over 45 degrees); the targets come from its own rays.
  if (!rays_ || image.spec.width != rays_->spec().width || image.spec.height != rays_->spec().height ||
      std::fabs(image.spec.fov_rad - rays_->spec().fov_rad) > 1e-9) {
    if (rays_) {
      logging::get("nbv")->info("range image {}: {}x{} over {:.2f} deg, the scene's sensor section says {}x{}: its own rays used",
                                image.sequence, image.spec.width, image.spec.height, image.spec.fov_rad * 180.0 / M_PI,
                                setup_.sensor.spec.width, setup_.sensor.spec.height);
    }
    rays_ = std::make_unique<sensor_model::RayTable>(image.spec);
  }
  auto timer = status_.time(std::string(dds::status_names::kStageUpdateTargets));
  sensor_position_m_ = T_world_sensor.translation();
  auto st = targets_->add_scan(image, *rays_, T_world_sensor);
  if (!st) {
    logging::get("nbv")->warn("scan {}: targets not extracted: {}", image.sequence, st.error().describe());
    return;
  }
  unlooked_.emplace_back(image, T_world_sensor);
  // A journal restored after a crash may hold more: the oldest scans' looks are the ones lost.
  while (unlooked_.size() > kMaxUnlookedScans) unlooked_.pop_front();
  logging::get("nbv")->info(
      "scan {}: {} discontinuities, {} silhouette pixels, {} targets added, {} seen and removed; of {} in view: {} seen through, "
      "{} missed ({} dropped after {} misses); {} held",
      image.sequence, st->discontinuities, st->silhouettes, st->added, st->removed_seen, st->in_view, st->seen_through, st->missed,
      st->removed_missed, settings_.targets.max_misses, targets_->size());
}

void NbvNode::restore_or_start_journal() {
  if (settings_.journal_file.empty()) return;
  auto log = logging::get("nbv");
  const auto& file = settings_.journal_file;
  std::optional<sensor_model::JournalContents> restored;
  if (std::filesystem::exists(file)) {
    auto contents = sensor_model::ScanJournal::read(file);
    if (!contents) throw ConfigError(contents.error().message);
    if (contents->torn_bytes > 0) log->warn("{}: a torn last record of {} bytes dropped", file.string(), contents->torn_bytes);
    for (const auto& scan : contents->scans) {
      if (!scan.corrected) throw ConfigError(fmt::format("{}: scan {} has no registered pose", file.string(), scan.image.sequence));
      add_to_targets(scan.image, *scan.corrected);
      last_processed_seq_ = std::max(last_processed_seq_, scan.image.sequence);
    }
    log->info("targets restored from {}: {} scans taken in again, {} targets held, last scan {}", file.string(),
              contents->scans.size(), targets_->size(), last_processed_seq_);
    restored = std::move(*contents);
  }
  auto journal = restored ? sensor_model::ScanJournal::append_to(file, *restored) : sensor_model::ScanJournal::create(file, 0);
  if (!journal) throw ConfigError(journal.error().message);
  journal_ = std::move(*journal);
}

void NbvNode::on_model(msg::ModelUpdate&& update) {
  if (update.base_model_version() == 0 && model_version_ != 0) {
    // The whole model, sent when a reader joins (this one after a restart, or another): it adds
    // what is missing; a point held already may be newer than this copy of it.
    std::size_t added = 0;
    for (const auto& p : update.points()) {
      const Eigen::Vector3f q(p.position_m()[0], p.position_m()[1], p.position_m()[2]);
      if (q.allFinite()) added += model_.try_emplace(p.id(), q).second;
    }
    if (update.model_version() > model_version_) model_version_ = update.model_version();
    if (added) logging::get("nbv")->info("whole model v{}: {} points it lacked added", update.model_version(), added);
    status_.set_versions(replica_.version(), model_version_);
    return;
  }
  if (update.model_version() <= model_version_ && model_version_ != 0) return;  // stale or repeated
  if (update.base_model_version() != model_version_) {
    ++model_gaps_;
    logging::get("nbv")->warn("model update {} -> {} while holding {}: a gap, applied on top",
                              update.base_model_version(), update.model_version(), model_version_);
  }
  for (const auto& p : update.points()) {
    const Eigen::Vector3f q(p.position_m()[0], p.position_m()[1], p.position_m()[2]);
    if (q.allFinite()) model_[p.id()] = q;
  }
  model_version_ = update.model_version();
  status_.set_versions(replica_.version(), model_version_);
}

void NbvNode::on_delta(msg::MapDelta&& delta) {
  if (!same_grid(delta.grid(), replica_.map().spec())) {
    logging::get("nbv")->warn("map delta for another grid ignored");
    return;
  }
  auto r = replica_.on_delta(std::span<const std::uint8_t>(delta.payload().data(), delta.payload().size()));
  if (!r) logging::get("nbv")->warn("map delta {} -> {}: {}", delta.base_version(), delta.new_version(), r.error().describe());
  status_.set_versions(replica_.version(), model_version_);
}

void NbvNode::on_snapshot(msg::MapSnapshot&& snapshot) {
  auto r = replica_.on_snapshot(std::span<const std::uint8_t>(snapshot.payload().data(), snapshot.payload().size()));
  if (!r) logging::get("nbv")->warn("map snapshot {}: {}", snapshot.version(), r.error().describe());
  status_.set_versions(replica_.version(), model_version_);
}

std::optional<std::string> NbvNode::not_ready(const msg::ViewPlanRequest& req, bool& never) const {
  never = false;
  if (replica_.version() > req.map_version()) {
    never = true;
    return fmt::format("map version {} is superseded (holding {})", req.map_version(), replica_.version());
  }
  if (model_version_ > req.model_version()) {
    never = true;
    return fmt::format("model version {} is superseded (holding {})", req.model_version(), model_version_);
  }
  if (replica_.version() < req.map_version())
    return fmt::format("map version {} not received (holding {})", req.map_version(), replica_.version());
  if (model_version_ < req.model_version())
    return fmt::format("model version {} not received (holding {})", req.model_version(), model_version_);
  // the targets of the request's scan (or of the scan that produced this model version) must be in
  const std::uint64_t seq = req.header().scan_sequence();
  const bool scan_in = seq > 0 ? last_processed_seq_ >= seq : true;
  const bool model_scan_in = req.model_version() == 0 || targets_model_version_ >= req.model_version();
  if (!scan_in && !model_scan_in)
    return fmt::format("scan {} (model version {}) not turned into targets yet (range image or registration missing)", seq,
                       req.model_version());
  return std::nullopt;
}

void NbvNode::on_request(msg::ViewPlanRequest&& request) {
  ++requests_taken_;
  if (request.top_k() < 1 || request.top_k() > msg::kMaxViewCandidates) {
    reply(request, msg::kViewPlanBadRequest, fmt::format("top_k {} not in 1..{}", request.top_k(), msg::kMaxViewCandidates), {});
    return;
  }
  if (!(request.time_budget_s() > 0.0) || !std::isfinite(request.time_budget_s())) {
    reply(request, msg::kViewPlanBadRequest, "time_budget_s must be > 0", {});
    return;
  }
  if (!(request.near_radius_m() >= 0.0 && request.near_radius_m() <= 10.0)) {
    reply(request, msg::kViewPlanBadRequest, fmt::format("near_radius_m {} not in 0..10", request.near_radius_m()), {});
    return;
  }
  if (request.near_radius_m() > 0.0 && !dds::to_eigen(request.near_position_m()).allFinite()) {
    reply(request, msg::kViewPlanBadRequest, "near_position_m is not finite", {});
    return;
  }
  if (auto m = dds::from_msg(request.method()); !m) {
    reply(request, msg::kViewPlanBadRequest, m.error().message, {});
    return;
  }
  if (auto t = to_targets(request); !t) {
    reply(request, msg::kViewPlanBadRequest, t.error().message, {});
    return;
  }
  const double wait_s = std::min(settings_.max_version_wait_s, request.time_budget_s());
  if (pending_.size() >= settings_.max_pending_requests) {
    const std::string reason = fmt::format("refused: {} requests already wait for a version", pending_.size());
    status_.count_dropped();
    if (refused_.count()) {
      logging::get("nbv")->warn("view plan request {} refused ({} so far): {}", request.request_id(), refused_.total(), reason);
    }
    reply(request, msg::kViewPlanVersionUnavailable, reason, {}, false);
    return;
  }
  pending_.push_back({std::move(request), Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(wait_s))});
  serve_pending();
}

void NbvNode::serve_pending() {
  for (auto it = pending_.begin(); it != pending_.end();) {
    bool never = false;
    const auto why = not_ready(it->request, never);
    if (!why) {
      answer(it->request);
    } else if (never || Clock::now() >= it->deadline) {
      reply(it->request, msg::kViewPlanVersionUnavailable, *why, {});
    } else {
      ++it;
      continue;
    }
    it = pending_.erase(it);
  }
}

void NbvNode::count_frontier_looks() {
  for (const auto& [image, T_world_sensor] : unlooked_) looks_.add_scan(image, T_world_sensor, replica_.map(), targets_->roi());
  unlooked_.clear();
}

nbv::CoverageEstimate NbvNode::coverage_estimate() const {
  std::vector<Eigen::Vector3f> model;
  model.reserve(model_.size());
  for (const auto& [id, p] : model_) model.push_back(p);
  std::vector<Eigen::Vector3d> targets;
  targets.reserve(targets_->size());
  for (const auto& t : targets_->targets()) targets.push_back(t.position_m);
  return nbv::estimate_coverage(model, targets, replica_.map(), targets_->roi(), settings_.targets.spacing_m, &looks_);
}

void NbvNode::answer(const msg::ViewPlanRequest& request) {
  const auto t0 = Clock::now();
  auto log = logging::get("nbv");
  const nbv::Method method = *dds::from_msg(request.method());
  const auto given = *to_targets(request);
  {
    auto timer = status_.time(std::string(dds::status_names::kStageUpdateTargets));
    const std::size_t pruned = targets_->prune_resolved(replica_.map());
    if (pruned) log->info("{} targets resolved by the map (no unknown voxel around them)", pruned);
  }
  msg::ViewCandidates out;
  const std::size_t target_count = given.empty() ? targets_->size() : given.size();
  out.target_count(static_cast<std::uint32_t>(target_count));
  count_frontier_looks();
  const nbv::CoverageEstimate estimate = coverage_estimate();
  out.coverage_estimate(estimate.value());
  log->info("coverage estimate {:.1f} %: {} model cells; possibly unseen: {} target, {} frontier, {} map-only cells "
            "({} frontier cells given up after {} looks)",
            100.0 * estimate.value(), estimate.model_cells, estimate.target_cells, estimate.frontier_cells,
            estimate.map_only_cells, estimate.given_up_cells, settings_.targets.frontier_max_misses);
  if (target_count == 0 && method == nbv::Method::kPaper) {
    reply(request, msg::kViewPlanNoTargets, "no targets left: every discontinuity has been seen", std::move(out));
    return;
  }
  std::vector<Eigen::Vector3f> model_points;
  model_points.reserve(model_.size());
  for (const auto& [id, p] : model_) model_points.push_back(p);
  nbv::PlanInput input;
  input.targets = targets_->mutable_targets();
  input.given_targets = given;
  input.map = &replica_.map();
  input.model_points = model_points;
  input.sequence = request.header().scan_sequence();
  input.sensor_position_m = sensor_position_m_;
  if (request.near_radius_m() > 0.0) input.near = nbv::NearFilter{dds::to_eigen(request.near_position_m()), request.near_radius_m()};
  Expected<nbv::PlanResult> result = fail(ErrorCode::kFailed, "not run");
  {
    auto timer = status_.time("nbv");
    planner_->set_top_k(static_cast<int>(request.top_k()));  // from the request (validated at entry)
    result = planner_->plan(input, method);
  }
  if (!result) {
    reply(request, result.error().code == ErrorCode::kInvalidArgument ? msg::kViewPlanBadRequest : msg::kViewPlanFailed,
          result.error().message, std::move(out));
    return;
  }
  for (const auto& c : result->candidates) out.candidates().push_back(to_msg(c));
  out.planning_time_s(std::chrono::duration<double>(Clock::now() - t0).count());
  log->info("request {}: {} on {} targets: {} candidates (best sees {}), normals {:.1f} ms, occlusion grid {:.1f} ms, "
            "search {:.1f} ms ({} rays, {} occluded), selection {:.1f} ms ({} positions too near occupied space), "
            "total {:.1f} ms",
            request.request_id(), nbv::to_string(method), result->targets_used, result->candidates.size(),
            result->candidates.empty() ? 0U : result->candidates.front().count, result->normals_ms, result->grid_ms,
            result->search.total_ms, result->search.occlusion_rays, result->search.occluded, result->selection.ms,
            result->selection.blocked_positions, result->total_ms);
  if (result->candidates.empty()) {
    reply(request, msg::kViewPlanNoCandidates,
          fmt::format("no viewpoint sees a target with enough overlap ({} examined, {} below overlap)",
                      result->selection.examined, result->selection.rejected_overlap),
          std::move(out));
    return;
  }
  reply(request, msg::kViewPlanOk, "", std::move(out));
}

void NbvNode::reply(const msg::ViewPlanRequest& request, msg::ViewPlanStatus status, const std::string& reason,
                    msg::ViewCandidates&& out, bool log) {
  out.header(dds::make_header(settings_.run_id.empty() ? request.header().run_id().to_string() : settings_.run_id,
                              request.header().scan_sequence(), "world"));
  out.request_id(request.request_id());
  out.status(status);
  out.reason(reason.substr(0, 256));
  out.map_version(replica_.version());
  out.model_version(model_version_);
  if (log && status != msg::kViewPlanOk) logging::get("nbv")->warn("request {}: {}: {}", request.request_id(), dds::to_string(status), reason);
  if (auto ok = candidates_.write(out); !ok) logging::get("nbv")->error("{}", ok.error().describe());
}

}  // namespace vantage::nbv_node
