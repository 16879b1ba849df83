#include "registration_node.hpp"

#include <fmt/format.h>

#include <atomic>
#include <csignal>

#include "convert.hpp"
#include "vantage/dds/convert.hpp"
#include "vantage/dds/status_names.hpp"
#include "vantage/logging/log.hpp"

namespace vantage::registration::node {
namespace {

std::atomic<bool> g_request{false};
extern "C" void on_request_signal(int) { g_request.store(true); }

}  // namespace

void install_request_signal() {
  struct sigaction action {};
  action.sa_handler = on_request_signal;
  sigemptyset(&action.sa_mask);
  sigaction(SIGUSR1, &action, nullptr);
}

RegistrationNode::RegistrationNode(dds::Participant& participant, const RegistrarSettings& settings, const NodeSettings& node)
    : node_(node),
      registrar_(settings),
      images_(participant.reader(dds::topics::kRangeImage)),
      registered_(participant.writer(dds::topics::kRegisteredScan)),
      updates_(participant.writer(dds::topics::kModelUpdate)),
      loop_(participant),
      status_(participant, std::string(dds::status_names::kRegistration), node.run_id) {
  auto log = logging::get("registration");
  if (!node_.out_dir.empty()) {
    std::filesystem::create_directories(model_dir());
    const auto file = model_dir() / "checkpoint.bin";
    if (std::filesystem::exists(file)) {
      auto loaded = ObjectModel::load(file, settings.model);
      if (loaded) {
        log->info("model reloaded from {}: {} points, version {}", file.string(), loaded->size(), loaded->version());
        registrar_.restore(std::move(*loaded));
      } else {
        log->warn("checkpoint {} not used: {}", file.string(), loaded.error().describe());
      }
    }
  }
  status_.watch(images_);
  status_.watch_output(registered_);
  status_.watch_output(updates_);
  status_.attach(loop_);
  loop_.on(images_, [this](msg::RangeImage m) { on_image(m); });
  loop_.every(std::chrono::milliseconds(50), [this] {
    if (g_request.exchange(false)) write_outputs();
    publish_whole_model_to_new_readers();
  }, "request");
  status_.set_versions(0, registrar_.model().version());
  status_.set_state(msg::kStateReady);
}

void RegistrationNode::run() {
  loop_.run();
  shutdown();
}

void RegistrationNode::shutdown() {
  if (shut_down_) return;
  shut_down_ = true;
  status_.set_state(msg::kStateStopping, "writing the model");
  write_outputs();
  registered_.wait_for_acknowledgments(std::chrono::seconds(1));
  updates_.wait_for_acknowledgments(std::chrono::seconds(1));
}

void RegistrationNode::on_image(const msg::RangeImage& m) {
  auto log = logging::get("registration");
  auto image = dds::to_range_image(m);  // validates every field
  if (!image) {
    log->warn("rejected range image {}: {}", m.header().scan_sequence(), image.error().describe());
    status_.set_state(msg::kStateDegraded, fmt::format("rejected range image {}: {}", m.header().scan_sequence(), image.error().message));
    ScanResult bad;
    bad.sequence = m.header().scan_sequence();
    bad.status = ScanStatus::kDiscarded;
    bad.reason = FailureReason::kInvalidInput;
    bad.reason_text = image.error().message;
    bad.model_version = registrar_.model().version();
    ProcessOutcome out;
    out.scan = bad;
    publish(out);
    return;
  }
  const std::tuple<int, int, double> geometry{image->spec.width, image->spec.height, image->spec.fov_rad};
  if (!rays_.contains(geometry) && rays_.size() >= kMaxRayTables) {
    // A run has one or two sensor geometries; images of ever new ones (a flood) must not each keep
    // a table (~1.1 MB at 256 x 256): the cache starts again (docs/bounds.md).
    if (ray_evictions_.count()) {
      log->warn("range image {}: sensor geometry {}x{} over {:.4f} rad is one more than {}: the ray tables are dropped "
                "and built again ({} so far)",
                image->sequence, image->spec.width, image->spec.height, image->spec.fov_rad, kMaxRayTables,
                ray_evictions_.total());
    }
    rays_.clear();
  }
  auto& rays = rays_[geometry];
  if (!rays) rays = std::make_unique<sensor_model::RayTable>(image->spec);
  publish_whole_model_to_new_readers();  // before the model changes: one that joined so far gets it whole
  status_.set_state(msg::kStateBusy, fmt::format("registering scan {}", image->sequence));
  ScanInput scan = scan_from_image(*image, *rays, node_.filter);
  if (node_.robot_spheres) {
    robot_.clear();
    node_.robot_spheres(image->joints_rad, robot_);
    if (const std::size_t dropped = drop_robot_points(scan, robot_); dropped > 0)
      log->info("scan {}: {} returns from the robot itself dropped", image->sequence, dropped);
  }
  const ProcessOutcome out = registrar_.process(scan);
  publish(out);
  if (!out.updates.empty()) checkpoint();
  const ScanResult& r = out.scan;
  status_.record("register", r.register_s);
  status_.record("fuse", r.fuse_s);
  status_.set_last_sequence(r.sequence);
  status_.set_versions(0, registrar_.model().version());
  status_.count_processed();
  const std::string detail =
      fmt::format("scan {}: {} rmse {:.2f} mm overlap {:.2f} correction {:.1f} mm {:.3f} deg, {:.1f}+{:.1f} ms{}{}", r.sequence,
                  to_string(r.status), 1e3 * r.rmse_m, r.overlap, 1e3 * r.correction_m, r.correction_rad * 57.29578,
                  1e3 * r.register_s, 1e3 * r.fuse_s, r.reason_text.empty() ? "" : ": ", r.reason_text);
  if (r.status == ScanStatus::kRegistered || r.status == ScanStatus::kModelInitialised) log->info("{} -> model v{}", detail, r.model_version);
  else log->warn("{} -> model v{}", detail, r.model_version);
  status_.set_state(r.status == ScanStatus::kRegistered || r.status == ScanStatus::kModelInitialised ? msg::kStateReady
                                                                                                     : msg::kStateDegraded,
                    detail);
}

void RegistrationNode::publish(const ProcessOutcome& out) {
  auto log = logging::get("registration");
  // Updates first: a consumer that sees the RegisteredScan's model version can already have it.
  for (const auto& u : out.updates) {
    if (auto ok = updates_.write(to_msg(dds::make_header(node_.run_id, out.scan.sequence, "world"), u)); !ok)
      log->warn("model update v{}: {}", u.new_version, ok.error().describe());
  }
  const auto send = [&](const ScanResult& r) {
    if (auto ok = registered_.write(to_msg(dds::make_header(node_.run_id, r.sequence, "world"), r)); !ok)
      log->warn("registered scan {}: {}", r.sequence, ok.error().describe());
  };
  send(out.scan);
  for (const auto& r : out.retried) send(r);
}

// ModelUpdate is a volatile stream of changes: a reader that joins late (an nbv started again, a
// monitor) would hold only what is fused after it came. When the matched readers grow, the whole
// model goes out once as an update from version 0; a reader that has it all already sees nothing
// newer in it (docs/contracts.md, "What a restart loses").
void RegistrationNode::publish_whole_model_to_new_readers() {
  const std::size_t readers = updates_.matched();
  const bool joined = readers > update_readers_;
  update_readers_ = readers;
  const ObjectModel& model = registrar_.model();
  if (!joined || model.empty()) return;
  ModelUpdate whole;
  whole.base_version = 0;
  whole.new_version = model.version();
  whole.changed.assign(model.points().begin(), model.points().end());
  if (auto ok = updates_.write(to_msg(dds::make_header(node_.run_id, 0, "world"), whole)); !ok) {
    logging::get("registration")->warn("whole model v{} for a new reader: {}", whole.new_version, ok.error().describe());
    return;
  }
  logging::get("registration")->info("whole model v{} ({} points) sent: a reader of the model updates joined ({} now)",
                                     whole.new_version, whole.changed.size(), readers);
}

void RegistrationNode::checkpoint() {
  if (node_.out_dir.empty()) return;
  if (auto ok = registrar_.model().save(model_dir() / "checkpoint.bin"); !ok)
    logging::get("registration")->warn("checkpoint: {}", ok.error().describe());
}

void RegistrationNode::write_outputs() {
  auto log = logging::get("registration");
  if (node_.out_dir.empty() || registrar_.model().empty()) return;
  checkpoint();
  // The output less its outliers (stray returns fused where no surface is); the checkpoint keeps all.
  std::size_t outliers = 0;
  const auto points = without_outliers(registrar_.model().points(), node_.outliers, &outliers);
  if (outliers > 0) log->info("{} isolated points seen once left out of the model's output", outliers);
  for (const auto& r : {save_cloud_ply(model_dir() / "cloud.ply", points), save_cloud_pcd(model_dir() / "cloud.pcd", points)})
    if (!r) log->warn("cloud: {}", r.error().describe());
  auto mesh = build_mesh(points, node_.mesh);
  if (!mesh) {
    log->warn("mesh: {}", mesh.error().describe());
    return;
  }
  if (auto ok = save_mesh(model_dir() / "mesh.ply", *mesh); !ok) log->warn("mesh: {}", ok.error().describe());
  log->info("model written to {}: {} points, {} triangles", model_dir().string(), points.size(), mesh->triangles.size());
}

}  // namespace vantage::registration::node
