#include "vantage/dds/status_publisher.hpp"

#include <algorithm>
#include <stdexcept>

#include <fmt/format.h>

#include "vantage/dds/convert.hpp"
#include "vantage/logging/log.hpp"

namespace vantage::dds {

StatusPublisher::StatusPublisher(Participant& participant, std::string service, std::string run_id)
    : writer_(participant.writer(topics::kStatus)), service_(std::move(service)), run_id_(std::move(run_id)) {
  publish();
}

StatusPublisher::~StatusPublisher() {
  state_ = msg::kStateStopping;
  try {
    publish();
    // The process usually ends right after: give the last word a moment to be acknowledged.
    writer_.wait_for_acknowledgments(std::chrono::seconds(1));
  } catch (...) {  // never throw from a destructor
  }
}

void StatusPublisher::set_state(msg::ServiceState state, std::string detail) {
  if (state == state_ && detail == detail_) return;
  state_ = state;
  detail_ = std::move(detail);
  publish();
}

void StatusPublisher::set_versions(std::uint64_t map_version, std::uint64_t model_version) {
  map_version_ = map_version;
  model_version_ = model_version;
}

void StatusPublisher::record(const std::string& stage, double seconds) {
  auto it = std::find_if(stages_.begin(), stages_.end(), [&](const Stage& s) { return s.name == stage; });
  if (it == stages_.end()) {
    if (stages_.size() >= msg::kMaxStages) return;
    stages_.push_back(Stage{stage});
    it = stages_.end() - 1;
  }
  it->last_s = seconds;
  it->sum_s += seconds;
  it->max_s = std::max(it->max_s, seconds);
  ++it->count;
}

void StatusPublisher::publish() {
  msg::ServiceStatus m;
  m.header(make_header(run_id_, last_sequence_, ""));
  m.service(service_);
  m.state(state_);
  m.detail(detail_);
  m.last_sequence(last_sequence_);
  m.map_version(map_version_);
  m.model_version(model_version_);
  m.processed_count(processed_);
  std::uint64_t rejected = dropped_;
  for (const auto& input : inputs_) rejected += input.rejected();
  m.rejected_count(rejected);
  published_unmatched_ = unmatched_inputs();
  m.unmatched_inputs(published_unmatched_);
  published_outputs_ = matched_outputs();
  for (std::size_t k = 0; k < outputs_.size(); ++k) {
    msg::OutputMatch o;
    o.topic(outputs_[k].topic);
    o.matched_readers(published_outputs_[k]);
    m.outputs().push_back(o);
  }
  for (const auto& s : stages_) {
    msg::StageTiming t;
    t.stage(s.name);
    t.last_s(s.last_s);
    t.mean_s(s.count > 0 ? s.sum_s / static_cast<double>(s.count) : 0.0);
    t.max_s(s.max_s);
    t.count(s.count);
    m.stages().push_back(t);
  }
  if (auto ok = writer_.write(m); !ok) logging::get("dds")->warn("status of {}: {}", service_, ok.error().message);
}

std::uint32_t StatusPublisher::unmatched_inputs() const {
  return static_cast<std::uint32_t>(std::count_if(inputs_.begin(), inputs_.end(), [](const Input& i) { return !i.matched(); }));
}

void StatusPublisher::add_output(std::string topic, std::function<std::size_t()> matched) {
  if (outputs_.size() >= msg::kMaxOutputs) {
    throw std::logic_error(fmt::format("status of {}: more than {} outputs ({})", service_, msg::kMaxOutputs, topic));
  }
  outputs_.push_back({std::move(topic), std::move(matched)});
}

std::vector<std::uint32_t> StatusPublisher::matched_outputs() const {
  std::vector<std::uint32_t> out;
  out.reserve(outputs_.size());
  for (const auto& o : outputs_) out.push_back(static_cast<std::uint32_t>(o.matched()));
  return out;
}

void StatusPublisher::attach(WaitLoop& loop, std::chrono::nanoseconds period) {
  loop.every(period, [this] { publish(); }, "status:" + service_);
  // Matching is what a coordinator (inputs) and a peer reading an output wait for: tell them without
  // waiting for the heartbeat.
  loop.every(std::chrono::milliseconds(50), [this] {
    if (unmatched_inputs() != published_unmatched_ || matched_outputs() != published_outputs_) publish();
  }, "status-matching:" + service_);
}

}  // namespace vantage::dds
