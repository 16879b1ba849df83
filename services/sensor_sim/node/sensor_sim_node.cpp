#include "sensor_sim_node.hpp"

#include <algorithm>
#include <chrono>

#include "convert.hpp"
#include "vantage/dds/convert.hpp"
#include "vantage/dds/status_names.hpp"
#include "vantage/logging/log.hpp"

namespace vantage::sensor_sim::node {
namespace {

double steady_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

bool at_rest(const msg::JointState& m) {
  const auto& v = m.velocities_rad_s();
  return std::all_of(v.begin(), v.end(), [](double x) { return x == 0.0; });
}

}  // namespace

SensorSimNode::SensorSimNode(dds::Participant& participant, SimulatedSensor& sensor, const NodeSettings& settings)
    : sensor_(sensor),
      settings_(settings),
      requests_(participant.reader(dds::topics::kScanRequest)),
      reported_(participant.reader(dds::topics::kJointState)),
      truth_(participant.reader(dds::topics::kTrueJointState)),
      images_(participant.writer(dds::topics::kRangeImage)),
      loop_(participant),
      status_(participant, std::string(dds::status_names::kSensor), settings.run_id) {
  status_.watch(requests_);
  status_.watch(reported_);
  status_.watch(truth_);
  status_.watch_output(images_);
  status_.attach(loop_);
  loop_.on(requests_, [this](msg::ScanRequest m) { on_request(m); });
  loop_.on(reported_, [this](msg::JointState m) { on_reported(m); });
  loop_.on(truth_, [this](msg::JointState m) { on_true(m); });
  // Requests waiting for a fresh joint state are retried (and expired) here.
  loop_.every(std::chrono::milliseconds(20), [this] { serve(); }, "serve");
  status_.set_state(msg::kStateReady);
}

void SensorSimNode::run() { loop_.run(); }

void SensorSimNode::on_request(const msg::ScanRequest& m) {
  auto log = logging::get("sensor");
  auto req = from_msg(m);
  if (!req) {
    log->warn("rejected scan request: {}", req.error().message);
    return;
  }
  if (answered_.contains(req->request_id)) {
    log->warn("scan request {} already answered: ignored", req->request_id);
    return;
  }
  if (pending_.size() >= settings_.max_pending_requests) {
    status_.count_dropped();
    if (dropped_.count()) {
      log->warn("scan request {} dropped ({} so far): {} requests already wait", req->request_id, dropped_.total(),
                pending_.size());
    }
    return;
  }
  pending_.push_back({req->request_id, req->scan_sequence, req->run_id.empty() ? settings_.run_id : req->run_id, steady_s()});
  serve();
}

void SensorSimNode::on_reported(const msg::JointState& m) {
  ++states_taken_;
  auto q = joints_from_msg(m, sensor_.arm());
  if (!q) {
    logging::get("sensor")->warn("rejected joint state: {}", q.error().message);
    return;
  }
  q_reported_ = *q;
  reported_at_s_ = steady_s();
  reported_stamp_ns_ = m.header().stamp_ns();
  reported_at_rest_ = at_rest(m);
  serve();
}

void SensorSimNode::on_true(const msg::JointState& m) {
  ++states_taken_;
  auto q = joints_from_msg(m, sensor_.arm());
  if (!q) {
    logging::get("sensor")->warn("rejected true joint state: {}", q.error().message);
    return;
  }
  q_true_ = *q;
  true_at_s_ = steady_s();
  true_stamp_ns_ = m.header().stamp_ns();
  true_at_rest_ = at_rest(m);
  serve();
}

void SensorSimNode::serve() {
  auto log = logging::get("sensor");
  while (!pending_.empty()) {
    const Pending p = pending_.front();
    const double now = steady_s();
    const bool after = settings_.states_after_request;
    const bool reported_fresh = q_reported_ && now - reported_at_s_ <= settings_.max_state_age_s &&
                                (!after || (reported_at_s_ >= p.received_s && reported_at_rest_));
    const bool truth_fresh = settings_.true_from_reported ||
                             (q_true_ && now - true_at_s_ <= settings_.max_state_age_s && true_stamp_ns_ == reported_stamp_ns_ &&
                              (!after || (true_at_s_ >= p.received_s && true_at_rest_)));
    if (!reported_fresh || !truth_fresh) {
      if (now - p.received_s > settings_.state_wait_s) {
        log->error("scan request {} dropped: no fresh {} joint state within {:.1f} s", p.request_id,
                   reported_fresh ? "true" : "reported", settings_.state_wait_s);
        status_.set_state(msg::kStateDegraded, "no fresh joint state");
        pending_.pop_front();
        continue;
      }
      return;  // wait for the states
    }
    pending_.pop_front();
    const kinematics::Joints q_true = settings_.true_from_reported ? *q_reported_ : *q_true_;
    status_.set_state(msg::kStateBusy);
    const double stamp_s = static_cast<double>(dds::now_ns()) * 1e-9;
    Expected<sensor_model::RangeImage> image = [&] {
      auto timer = status_.time("scan");
      return sensor_.scan(q_true, *q_reported_, p.sequence, stamp_s);
    }();
    if (!image) {
      log->error("scan {} failed: {}", p.sequence, image.error().message);
      status_.set_state(msg::kStateDegraded, image.error().message);
      continue;
    }
    auto message = dds::to_msg(*image, p.run_id, "sensor", p.request_id);
    if (!message) {
      log->error("scan {} not publishable: {}", p.sequence, message.error().message);
      continue;
    }
    if (auto ok = images_.write(*message); !ok) {
      log->error("scan {}: {}", p.sequence, ok.error().message);
      continue;
    }
    if (answered_.insert(p.request_id).second) answered_order_.push_back(p.request_id);
    while (answered_order_.size() > settings_.max_answered_ids) {
      answered_.erase(answered_order_.front());
      answered_order_.pop_front();
    }
    ++published_;
    status_.set_last_sequence(p.sequence);
    status_.count_processed();
    status_.set_state(msg::kStateReady);
    log->info("scan {} (request {}) published", p.sequence, p.request_id);
  }
}

}  // namespace vantage::sensor_sim::node
