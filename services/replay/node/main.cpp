// vantage_replay: plays a recording (vantage_record's MCAP) onto a DDS domain, or stands in for a
// service with it.
//   vantage_replay FILE [--domain N] [--topics T ...] [--rate R | --fast] [--await-replies] [--check]
//   vantage_replay --as sensor_sim FILE [--domain N] [--run-id R] [--rate R]
// Exit codes: 0 played; 1 some messages not sent, acknowledged or answered; 2 bad command line;
// 3 the recording is refused (corrupt, unknown or differing schema, no such topic).
#include <fmt/format.h>

#include <cstdio>
#include <string>
#include <vector>

#include "player.hpp"
#include "sensor_stand_in.hpp"
#include "vantage/core/process.hpp"
#include "vantage/dds/topics.hpp"
#include "vantage/dds/types.hpp"
#include "vantage/dds/wait_loop.hpp"
#include "vantage/logging/log.hpp"
#include "vantage/node/runtime.hpp"
#include "vantage/replay/pacing.hpp"
#include "vantage/replay/recording.hpp"

using namespace vantage;

namespace {

constexpr int kExitIncomplete = 1, kExitUsage = 2, kExitRefused = 3;

std::vector<replay::KnownTopic> known_topics() {
  std::vector<replay::KnownTopic> known;
  dds::topics::for_each([&](const auto& topic) {
    typename dds::TypeSupportOf<typename std::decay_t<decltype(topic)>::Message>::PubSub type;
    known.push_back({std::string(topic.name), type.getName(), std::string(topic.role)});
  });
  return known;
}

std::chrono::nanoseconds seconds(double s) {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::duration<double>(s));
}

void print_recording(const replay::Recording& r) {
  const auto& run = r.run_info();
  const auto field = [&](const char* key) {
    const auto it = run.find(key);
    return it == run.end() || it->second.empty() ? std::string("?") : it->second;
  };
  const double duration_s = r.end_ns() > r.start_ns() ? static_cast<double>(r.end_ns() - r.start_ns()) * 1e-9 : 0.0;
  std::printf("replay: %s: run %s (scene %s, seed %s, method %s), %llu messages on %zu topics over %.3f s\n",
              r.path().string().c_str(), field("run_id").c_str(), field("scene").c_str(), field("seed").c_str(),
              field("method").c_str(), static_cast<unsigned long long>(r.played_messages()), r.played().size(), duration_s);
  for (const auto& c : r.played()) {
    std::printf("replay:   %-32s %8llu  %s\n", c.topic.topic.c_str(), static_cast<unsigned long long>(c.messages),
                c.topic.type_name.c_str());
  }
  for (const auto& s : r.skipped()) std::printf("replay:   not played: %s\n", s.c_str());
  if (r.truncation()) {
    std::printf("replay: %s is %s; every message of its complete chunks is played\n", r.path().string().c_str(),
                replay::describe(*r.truncation(), r.start_ns()).c_str());
  }
  std::fflush(stdout);
}

}  // namespace

namespace {

int run_tool(int argc, char** argv) {
  CLI::App app{"Vantage replay: plays a recording (MCAP from vantage_record) onto a DDS domain, as recorded, or "
               "stands in for a service with it"};
  std::string file, as, run_id;
  std::vector<std::string> topics;
  int domain = -1;
  double rate = 1.0, wait_readers_s = 5.0, ack_timeout_s = 10.0, reply_timeout_s = 30.0;
  bool fast = false, await_replies = false, check_only = false;
  app.add_option("file", file, "the recording (run.mcap)")->required()->check(CLI::ExistingFile);
  app.add_option("--domain", domain, "DDS domain id");
  app.add_option("--topics", topics, "play only these topics (default: every topic of this build in the file)");
  app.add_option("--rate", rate, "pace factor: 1 = as recorded, 2 = twice as fast, 0 = as fast as the readers "
                                 "acknowledge")->capture_default_str();
  app.add_flag("--fast", fast, "the same as --rate 0: each message waits for every reader's acknowledgement");
  app.add_flag("--await-replies", await_replies,
               "after a request whose reply topic is not played, wait for the live reply (same request id)");
  app.add_option("--reply-timeout", reply_timeout_s, "longest wait for one reply, s")->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--wait-readers", wait_readers_s, "longest wait at start for a reader on every played topic, s")
      ->check(CLI::NonNegativeNumber)->capture_default_str();
  app.add_option("--ack-timeout", ack_timeout_s, "rate 0: longest wait for one message's acknowledgements, s")
      ->check(CLI::PositiveNumber)->capture_default_str();
  app.add_flag("--check", check_only, "check the recording and list what would be played; no DDS");
  app.add_option("--as", as, "stand in for this service: sensor_sim answers each ScanRequest with its recorded "
                             "RangeImage")->check(CLI::IsMember({"sensor_sim"}));
  app.add_option("--run-id", run_id, "--as: run id for a request that has none");
  if (const auto code = node::parse(app, argc, argv)) return *code;
  if (fast) rate = 0.0;
  if (auto ok = replay::check_rate(rate); !ok) {
    std::fprintf(stderr, "vantage_replay: %s\n", ok.error().message.c_str());
    return kExitUsage;
  }
  if (!as.empty() && (!topics.empty() || await_replies)) {
    std::fprintf(stderr, "vantage_replay: --as %s plays nothing but its answers: no --topics or --await-replies\n",
                 as.c_str());
    return kExitUsage;
  }
  auto log = logging::get("replay");
  const auto known = known_topics();
  replay::OpenOptions options;
  options.topics = topics;
  if (!as.empty()) {
    options.topics = {std::string(dds::topics::kScanRequest.name), std::string(dds::topics::kRangeImage.name)};
    options.missing_topics_ok = true;  // a recording without requests is matched by scan sequence
  }
  auto recording = replay::Recording::open(file, known, options);
  if (!recording) {
    std::fprintf(stderr, "vantage_replay: refused: %s\n", recording.error().message.c_str());
    return kExitRefused;
  }
  print_recording(*recording);
  if (check_only) return 0;

  dds::install_signal_handlers();
  if (!as.empty()) {
    if (recording->channel(dds::topics::kRangeImage.name) == nullptr) {
      std::fprintf(stderr, "vantage_replay: refused: %s has no %s channel to answer scan requests with\n",
                   file.c_str(), std::string(dds::topics::kRangeImage.name).c_str());
      return kExitRefused;
    }
    auto archive = replay::node::load_scan_archive(*recording);
    if (!archive) {
      std::fprintf(stderr, "vantage_replay: refused: %s\n", archive.error().message.c_str());
      return kExitRefused;
    }
    dds::Participant participant(dds::ParticipantOptions().with_name("sensor").with_domain(domain));
    replay::node::StandInSettings settings;
    settings.run_id = run_id;
    settings.rate = rate;
    settings.source = std::filesystem::path(file).filename().string();
    replay::node::SensorStandIn stand_in(participant, *archive, settings);
    log->info("standing in for sensor_sim on domain {}: {} recorded images, {} recorded requests; ready",
              participant.domain_id(), archive->images(), archive->requests());
    stand_in.run();
    std::printf("replay: as sensor_sim: %llu scan requests answered, %llu without a recorded image\n",
                static_cast<unsigned long long>(stand_in.answered()),
                static_cast<unsigned long long>(stand_in.unanswered()));
    return stand_in.unanswered() > 0 ? kExitIncomplete : 0;
  }

  // One participant, every endpoint raw: a participant holds one type per name.
  dds::Participant participant(dds::ParticipantOptions().with_name("replay").with_domain(domain));
  replay::node::PlayerSettings settings;
  settings.rate = rate;
  settings.wait_readers = seconds(wait_readers_s);
  settings.ack_timeout = seconds(ack_timeout_s);
  settings.await_replies = await_replies;
  settings.reply_timeout = seconds(reply_timeout_s);
  replay::node::Player player(participant, *recording, settings);
  log->info("playing on domain {} at {}", participant.domain_id(),
            rate == 0.0 ? std::string("the readers' pace (acknowledged)") : fmt::format("rate {}", rate));
  auto report = player.play();
  if (!report) {
    std::fprintf(stderr, "vantage_replay: stopped: %s\n", report.error().message.c_str());
    return kExitRefused;
  }
  for (const auto& t : report->topics) {
    std::printf("replay:   %-32s %8llu played, %zu readers\n", t.topic.c_str(),
                static_cast<unsigned long long>(t.played), t.readers);
  }
  std::printf("replay: %llu of %llu messages played in %.3f s%s, %llu not sent, %llu not acknowledged, %llu of %llu "
              "replies timed out\n",
              static_cast<unsigned long long>(report->played),
              static_cast<unsigned long long>(recording->played_messages()), report->seconds,
              report->stopped ? " (stopped)" : "", static_cast<unsigned long long>(report->write_failures),
              static_cast<unsigned long long>(report->ack_timeouts),
              static_cast<unsigned long long>(report->reply_timeouts),
              static_cast<unsigned long long>(report->replies_awaited));
  std::fflush(stdout);
  const bool complete = !report->stopped && report->write_failures + report->ack_timeouts + report->reply_timeouts == 0;
  return complete ? 0 : kExitIncomplete;
}

}  // namespace

// The one catch ladder (docs/contracts.md, "Exit codes"): nothing this process throws ends in std::terminate.
int main(int argc, char** argv) {
  return vantage::run_main("replay", [&] { return run_tool(argc, argv); });
}
