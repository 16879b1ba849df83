#include "sensor_stand_in.hpp"

#include <fmt/format.h>

#include "vantage/dds/convert.hpp"
#include "vantage/dds/status_names.hpp"
#include "vantage/dds/raw.hpp"
#include "vantage/logging/log.hpp"
#include "vantage/replay/pacing.hpp"

namespace vantage::replay::node {

Expected<ScanArchive> load_scan_archive(const Recording& recording) {
  ScanArchive archive;
  std::optional<Error> error;
  const std::string requests(dds::topics::kScanRequest.name), images(dds::topics::kRangeImage.name);
  auto read = recording.read(
      [&](const PlayedChannel& c, const mcap::MessageView& m) {
        const auto bad = [&](const Error& e) {
          error = Error{ErrorCode::kInvalidArgument, fmt::format("{}: {}: the message logged at {} ns: {}",
                                                                 recording.path().string(), c.topic.topic,
                                                                 m.log_time_ns, e.message)};
          return false;
        };
        if (c.topic.topic == requests) {
          auto r = dds::from_cdr<msg::ScanRequest>(m.data);
          if (!r) return bad(r.error());
          archive.add_request({r->header().scan_sequence(), r->request_id(), m.log_time_ns});
        } else if (c.topic.topic == images) {
          auto image = dds::from_cdr<msg::RangeImage>(m.data);
          if (!image) return bad(image.error());
          const auto* begin = reinterpret_cast<const std::uint8_t*>(m.data.data());
          archive.add_image({image->header().scan_sequence(), image->request_id(), m.log_time_ns,
                             std::vector<std::uint8_t>(begin, begin + m.data.size())});
        }
        return true;
      },
      {requests, images});
  if (!read) return std::unexpected(read.error());
  if (error) return std::unexpected(*error);
  return archive;
}

SensorStandIn::SensorStandIn(dds::Participant& participant, const ScanArchive& archive, const StandInSettings& settings)
    : archive_(archive),
      settings_(settings),
      requests_(participant.reader(dds::topics::kScanRequest)),
      images_(participant.writer(dds::topics::kRangeImage)),
      loop_(participant),
      status_(participant, std::string(dds::status_names::kSensor), settings.run_id) {
  status_.watch(requests_);
  status_.watch_output(images_);
  status_.attach(loop_);
  loop_.on(requests_, [this](msg::ScanRequest m) { on_request(m); });
  loop_.every(std::chrono::milliseconds(5), [this] { serve(); }, "serve");
  status_.set_state(msg::kStateReady, fmt::format("stand-in: recorded scans from {} ({} images)", settings_.source,
                                                  archive_.images()));
}

void SensorStandIn::run() { loop_.run(); }

void SensorStandIn::on_request(const msg::ScanRequest& m) {
  auto log = logging::get("replay");
  const std::uint64_t sequence = m.header().scan_sequence(), id = m.request_id();
  // The same rules as vantage_sensor_sim: a requester retries with the same id, answered once.
  if (sequence == 0 || id == 0) {
    log->warn("rejected scan request: scan_sequence {} and request_id {} must be >= 1", sequence, id);
    return;
  }
  if (!seen_requests_.insert(id).second) {
    log->warn("scan request {} already answered: ignored", id);
    return;
  }
  const auto match = archive_.find(sequence);
  if (!match) {
    ++unanswered_;
    last_problem_ = fmt::format("no recorded range image for scan {} (request {}): not answered", sequence, id);
    log->error("{} (the recording has scans up to {})", last_problem_, archive_.last_sequence());
    publish_detail();
    return;
  }
  const auto latency = due_after(match->latency_ns, 0, settings_.rate);
  const std::string run_id = m.header().run_id().to_string();
  // A sensor's heartbeat carries the run it serves: the launcher takes another id for another run.
  if (!run_id.empty() && run_id != settings_.run_id) {
    settings_.run_id = run_id;
    status_.set_run_id(run_id);
  }
  pending_.push_back({id, sequence, run_id.empty() ? settings_.run_id : run_id, match->image,
                      std::chrono::steady_clock::now() + latency});
  serve();
}

void SensorStandIn::serve() {
  auto log = logging::get("replay");
  while (!pending_.empty() && pending_.front().due <= std::chrono::steady_clock::now()) {
    const Pending p = pending_.front();
    pending_.pop_front();
    auto image = dds::from_cdr<msg::RangeImage>(p.image->cdr);  // decoded at load: cannot fail here
    if (!image) {
      log->error("scan {}: {}", p.sequence, image.error().message);
      continue;
    }
    // Only what must match the live request changes; the ranges, pose and joints stay as recorded.
    msg::Header header = image->header();
    header.run_id(p.run_id);
    header.scan_sequence(p.sequence);
    header.stamp_ns(dds::now_ns());
    image->header(header);
    image->request_id(p.request_id);
    if (auto ok = images_.write(*image); !ok) {
      log->error("scan {}: {}", p.sequence, ok.error().message);
      continue;
    }
    ++answered_;
    status_.set_last_sequence(p.sequence);
    status_.count_processed();
    log->info("scan {} (request {}) answered with the image recorded for request {}", p.sequence, p.request_id,
              p.image->request_id);
    publish_detail();
  }
}

void SensorStandIn::publish_detail() {
  const std::string detail = fmt::format("stand-in: recorded scans from {}: {} answered, {} without a recorded image{}{}",
                                         settings_.source, answered_, unanswered_, last_problem_.empty() ? "" : "; ",
                                         last_problem_);
  status_.set_state(unanswered_ > 0 ? msg::kStateDegraded : msg::kStateReady, detail.substr(0, 256));
}

}  // namespace vantage::replay::node
