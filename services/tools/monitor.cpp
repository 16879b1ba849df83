// vantage_monitor: a live view of the pipeline. Prints every service's latest heartbeat
// (vantage/status: state, last scan, versions, counts, stage timings) and how many samples went
// by on the main topics, every --period seconds, until SIGINT/SIGTERM (or after --duration). The
// first line is the run's progress, from the coordinator's heartbeat: iteration, phase, coverage
// estimate, targets and the last iteration's reason in short.
//
//   vantage_monitor [--domain N] [--period 2] [--duration 0]

#include <chrono>
#include <cstdio>
#include <map>
#include <string>

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include "vantage/core/process.hpp"
#include "vantage/dds/participant.hpp"
#include "vantage/dds/wait_loop.hpp"

namespace {

using namespace std::chrono_literals;
namespace dds = vantage::dds;
namespace msg = vantage::msg;

// Counts samples on one topic (validated like in any node: rejected ones are counted apart).
template <typename T>
struct Counter {
  dds::Reader<T> reader;
  std::uint64_t count = 0;
  std::uint64_t last_sequence = 0;
};

}  // namespace

namespace {

int run_tool(int argc, char** argv) {
  CLI::App app{"Live view of the Vantage services and topics"};
  int domain = -1;
  double period_s = 2.0;
  double duration_s = 0.0;
  app.add_option("--domain", domain, "DDS domain id (default: $VANTAGE_DDS_DOMAIN or 0)");
  app.add_option("--period", period_s, "seconds between two reports")->check(CLI::PositiveNumber);
  app.add_option("--duration", duration_s, "stop after this many seconds (0: until Ctrl-C)");
  CLI11_PARSE(app, argc, argv);

  dds::install_signal_handlers();
  dds::Participant participant(dds::ParticipantOptions().with_name("vantage_monitor").with_domain(domain));
  auto status = participant.reader(dds::topics::kStatus);
  Counter<msg::RangeImage> images{participant.reader(dds::topics::kRangeImage)};
  Counter<msg::MapDelta> deltas{participant.reader(dds::topics::kMapDelta)};
  Counter<msg::RegisteredScan> registered{participant.reader(dds::topics::kRegisteredScan)};
  Counter<msg::ViewCandidates> candidates{participant.reader(dds::topics::kViewCandidates)};
  Counter<msg::PlanResult> plans{participant.reader(dds::topics::kPlanResult)};
  Counter<msg::MotionResult> motions{participant.reader(dds::topics::kMotionResult)};

  std::map<std::string, msg::ServiceStatus> services;
  dds::WaitLoop loop(participant);
  loop.on(status, [&](msg::ServiceStatus&& s) { services[s.service().to_string()] = std::move(s); });
  auto count = [&loop](auto& counter) {
    loop.on(counter.reader, [&counter](auto&& m) {
      ++counter.count;
      counter.last_sequence = m.header().scan_sequence();
    });
  };
  count(images);
  count(deltas);
  count(registered);
  count(candidates);
  count(plans);
  count(motions);

  auto report = [&] {
    std::printf("--- domain %d, %zu services alive\n", participant.domain_id(), status.alive_writers());
    if (const auto c = services.find("coordinator"); c != services.end()) {
      std::printf("run %s: %s\n", c->second.header().run_id().to_string().c_str(), c->second.detail().to_string().c_str());
    } else {
      std::printf("run: no coordinator heard yet\n");
    }
    std::printf("%-14s %-10s %8s %8s %8s %10s %9s  %s\n", "service", "state", "scan", "map_v", "model_v", "processed",
                "rejected", "output readers; stages (last/mean s)");
    for (const auto& [name, s] : services) {
      std::string stages;
      for (const auto& t : s.stages()) stages += fmt::format("{}={:.3f}/{:.3f} ", t.stage().to_string(), t.last_s(), t.mean_s());
      std::string state(dds::to_string(s.state()));
      if (s.unmatched_inputs() > 0) state += fmt::format("({} unconnected)", s.unmatched_inputs());
      // Each output's readers (its writer's matches) by the topic's last part, before the stages.
      std::string outputs;
      for (const auto& o : s.outputs()) {
        const std::string topic = o.topic().to_string();
        outputs += fmt::format("{}{}={}", outputs.empty() ? "readers " : " ", topic.substr(topic.rfind('/') + 1), o.matched_readers());
      }
      if (!outputs.empty()) stages = outputs + "; " + stages;
      std::printf("%-14s %-10s %8llu %8llu %8llu %10llu %9llu  %s%s\n", name.c_str(), state.c_str(), static_cast<unsigned long long>(s.last_sequence()),
                  static_cast<unsigned long long>(s.map_version()), static_cast<unsigned long long>(s.model_version()),
                  static_cast<unsigned long long>(s.processed_count()), static_cast<unsigned long long>(s.rejected_count()),
                  stages.c_str(),
                  s.detail().to_string().empty() || name == "coordinator" ? "" : (" | " + s.detail().to_string()).c_str());
    }
    auto line = [](const char* topic, const auto& c) {
      std::printf("  %-32s %8llu samples, last scan %llu, rejected %llu\n", topic, static_cast<unsigned long long>(c.count),
                  static_cast<unsigned long long>(c.last_sequence), static_cast<unsigned long long>(c.reader.rejected_count()));
    };
    line("vantage/sensor/range_image", images);
    line("vantage/map/delta", deltas);
    line("vantage/model/registered_scan", registered);
    line("vantage/nbv/candidates", candidates);
    line("vantage/motion/result", plans);
    line("vantage/arm/motion_result", motions);
    std::fflush(stdout);
  };
  loop.every(std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::duration<double>(period_s)), report, "report");
  if (duration_s > 0.0) {
    loop.every(std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::duration<double>(duration_s)),
               [&loop] { loop.stop(); }, "duration");
  }
  loop.run();
  report();
  return 0;
}

}  // namespace

// The one catch ladder (docs/contracts.md, "Exit codes"): nothing this process throws ends in std::terminate.
int main(int argc, char** argv) {
  return vantage::run_main("monitor", [&] { return run_tool(argc, argv); });
}
