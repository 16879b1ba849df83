#include "mapping_node.hpp"

#include <fmt/format.h>

#include <atomic>
#include <chrono>
#include <csignal>

#include "convert.hpp"
#include "vantage/dds/convert.hpp"
#include "vantage/dds/status_names.hpp"
#include "vantage/logging/log.hpp"

namespace vantage::mapping::node {
namespace {

std::atomic<bool> g_request{false};
extern "C" void on_request_signal(int) { g_request.store(true); }

double steady_s() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }

}  // namespace

void install_request_signal() {
  struct sigaction action {};
  action.sa_handler = on_request_signal;
  sigemptyset(&action.sa_mask);
  sigaction(SIGUSR1, &action, nullptr);
}

MappingNode::MappingNode(dds::Participant& participant, MappingCore& core, const NodeSettings& settings)
    : core_(core),
      settings_(settings),
      sync_(core.settings().use_registered_pose, core.settings().registered_pose_timeout_s),
      images_(participant.reader(dds::topics::kRangeImage)),
      registered_(participant.reader(dds::topics::kRegisteredScan)),
      deltas_(participant.writer(dds::topics::kMapDelta)),
      snapshots_(participant.writer(dds::topics::kMapSnapshot)),
      loop_(participant),
      status_(participant, std::string(dds::status_names::kMapping), settings.run_id) {
  status_.watch(images_);
  status_.watch(registered_);
  status_.watch_output(deltas_);
  status_.watch_output(snapshots_);
  status_.attach(loop_);
  loop_.on(images_, [this](msg::RangeImage m) { on_image(m); });
  loop_.on(registered_, [this](msg::RegisteredScan m) { on_registered(m); });
  loop_.every(std::chrono::milliseconds(20), [this] {
    process_ready();
    if (g_request.exchange(false)) {
      publish_snapshot();
      write_map();
    }
  }, "ready");
  loop_.every(std::chrono::milliseconds(500), [this] {
    if (core_.snapshot_due(steady_s())) publish_snapshot();
  }, "snapshot");
  status_.set_versions(core_.version(), 0);
  status_.set_state(msg::kStateReady);
}

void MappingNode::run() {
  loop_.run();
  shutdown();
}

void MappingNode::shutdown() {
  if (shut_down_) return;
  shut_down_ = true;
  status_.set_state(msg::kStateStopping, "writing the final map");
  publish_snapshot();
  write_map();
  // Let reliable readers have the last deltas and snapshot before the process goes.
  deltas_.wait_for_acknowledgments(std::chrono::seconds(1));
  snapshots_.wait_for_acknowledgments(std::chrono::seconds(1));
}

void MappingNode::on_image(const msg::RangeImage& m) {
  auto image = dds::to_range_image(m);
  if (!image) {
    ++rejected_;
    logging::get("mapping")->warn("rejected range image {}: {}", m.header().scan_sequence(), image.error().describe());
    status_.set_state(msg::kStateDegraded, fmt::format("rejected range image {}: {}", m.header().scan_sequence(), image.error().message));
    return;
  }
  sync_.add_image(std::move(*image), steady_s());
  process_ready();
}

void MappingNode::on_registered(const msg::RegisteredScan& m) {
  if (!core_.settings().use_registered_pose) return;
  auto c = correction_from_msg(m);
  if (!c) {
    logging::get("mapping")->warn("registered scan {}: bad pose ({}), using the measured pose", m.header().scan_sequence(), c.error().message);
    sync_.add_correction(m.header().scan_sequence(), std::nullopt, steady_s());
  } else {
    sync_.add_correction(c->sequence, c->pose, steady_s());
  }
  process_ready();
}

void MappingNode::process_ready() {
  auto log = logging::get("mapping");
  for (auto& ready : sync_.pop_ready(steady_s())) {
    if (ready.timed_out) log->warn("scan {}: no registration result in time, integrating at the measured pose", ready.image.sequence);
    status_.set_state(msg::kStateBusy, fmt::format("integrating scan {}", ready.image.sequence));
    auto r = core_.integrate(ready.image, ready.corrected);
    if (!r) {
      ++rejected_;
      log->warn("scan {} rejected, map unchanged: {}", ready.image.sequence, r.error().describe());
      status_.set_state(msg::kStateDegraded, fmt::format("scan {} rejected: {}", ready.image.sequence, r.error().message));
      continue;
    }
    ++integrated_;
    // Journal first: a delta published is always in the journal; a scan journaled whose delta was
    // not published (a kill between the two) is integrated again when the coordinator retakes it.
    if (journal_) {
      if (auto ok = journal_->append(ready.image, ready.corrected); !ok) {
        log->error("journal: {}; a restart would lose this map", ok.error().describe());
        journal_.reset();
      }
    }
    publish_update(*r);
    const auto& st = r->stats;
    status_.record(std::string(dds::status_names::kStageIntegrate), st.total_ms / 1e3);
    status_.record("trace", st.trace_ms / 1e3);
    status_.record("update", st.update_ms / 1e3);
    status_.record("encode", r->encode_ms / 1e3);
    status_.set_last_sequence(ready.image.sequence);
    status_.count_processed();
    const std::string detail = fmt::format("scan {}: {:.1f} ms ({} rays, {} endpoints, {} free, {} changed, delta {} B){}", ready.image.sequence,
                                           st.total_ms, st.rays_used, st.endpoints_distinct, st.free_distinct, st.changed, r->encoded.size(),
                                           r->pose_corrected ? ", registered pose" : "");
    log->info("{} -> map version {}", detail, r->new_version);
    status_.set_state(msg::kStateReady, detail);
  }
}

void MappingNode::seed(const kinematics::Joints& joints_rad, std::span<const map::Sphere> extra,
                       const std::optional<map::ScanIntegrator::HalfSpace>& above) {
  auto log = logging::get("mapping");
  auto seeded = core_.seed_free(joints_rad, extra, above);
  if (!seeded) {
    log->warn("seeding the robot volume failed: {}", seeded.error().describe());
    return;
  }
  publish_update(*seeded);
  log->info("robot volume at the initial joints{} seeded free: {} voxels -> map version {}", extra.empty() ? "" : " (with the arm's room and the base sweep)",
            seeded->change_count, seeded->new_version);
}

void MappingNode::publish_update(const UpdateOutcome& u) {
  const auto header = dds::make_header(settings_.run_id, u.sequence, "world");
  const auto m = delta_msg(header, u.base_version, u.new_version, core_.map().spec(), u.change_count, u.encoded);
  if (auto ok = deltas_.write(m); !ok) logging::get("mapping")->error("map delta {} -> {}: {}", u.base_version, u.new_version, ok.error().message);
  status_.set_versions(u.new_version, 0);
}

void MappingNode::publish_snapshot() {
  const auto t0 = std::chrono::steady_clock::now();
  const auto bytes = core_.snapshot();
  const auto header = dds::make_header(settings_.run_id, core_.last_sequence().value_or(0), "world");
  const auto m = snapshot_msg(header, core_.version(), core_.map().spec(), bytes);
  if (auto ok = snapshots_.write(m); !ok) {
    logging::get("mapping")->error("map snapshot {}: {}", core_.version(), ok.error().message);
    return;
  }
  core_.mark_snapshot_published(steady_s());
  status_.record("snapshot", std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  logging::get("mapping")->info("snapshot of map version {} published ({} B)", core_.version(), bytes.size());
}

void MappingNode::write_map() {
  if (settings_.final_map.empty()) return;
  auto log = logging::get("mapping");
  if (auto ok = core_.write_map(settings_.final_map); !ok) log->error("writing {}: {}", settings_.final_map.string(), ok.error().describe());
  else log->info("map version {} written to {}", core_.version(), settings_.final_map.string());
}

}  // namespace vantage::mapping::node
