// One-way latency of a full 256x256 range image (262 KB of ranges) between two processes on this
// host: this process writes a ping, dds_peer echoes it back, one-way = RTT / 2. Per participant
// profile (shared memory, shared memory + UDP, UDP loopback), median / p99 / min / max over
// --samples round trips, beside the reference figures of ../shared/docs/figures.md (Fast DDS
// 2.9.1 on a similar machine: ~0.1 ms on shared memory with a 32 MB segment, ~0.19 ms on UDP
// loopback with 4 MB socket buffers). The RTT includes what every node pays: serialisation, the
// transport, deserialisation and Reader<T>'s validation of all 65,536 values at both ends.
//
//   dds_latency_bench [--samples 1000] [--profiles vantage.local,vantage.udp[,vantage.shm]]

#include <algorithm>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <ctime>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "support/child_process.hpp"
#include "support/test_images.hpp"
#include "support/write_retrying.hpp"
#include "vantage/dds/domain.hpp"
#include "vantage/dds/participant.hpp"

namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;
using vantage::dds::Participant;
using vantage::dds::ParticipantOptions;
using vantage::dds::Topic;
using vantage::msg::RangeImage;

constexpr Topic<RangeImage> kPing{"vantage/test/ping", vantage::dds::role::kSensorData};
constexpr Topic<RangeImage> kPong{"vantage/test/pong", vantage::dds::role::kSensorData};

struct Stats {
  double median_us = 0, p99_us = 0, min_us = 0, max_us = 0;
  std::size_t samples = 0;
};

Stats summarise(std::vector<double> one_way_us) {
  std::sort(one_way_us.begin(), one_way_us.end());
  Stats s;
  s.samples = one_way_us.size();
  if (one_way_us.empty()) return s;
  auto at = [&](double q) {
    const auto i = static_cast<std::size_t>(q * static_cast<double>(one_way_us.size() - 1) + 0.5);
    return one_way_us[std::min(i, one_way_us.size() - 1)];
  };
  s.median_us = at(0.5);
  s.p99_us = at(0.99);
  s.min_us = one_way_us.front();
  s.max_us = one_way_us.back();
  return s;
}

// Returns one-way latencies in microseconds; empty on failure (the reason printed).
std::vector<double> run_profile(const std::string& profile, int domain, int samples, int warmup) {
  Participant participant(ParticipantOptions().with_name("latency_bench").with_domain(domain).with_profile(profile));
  auto ping = participant.writer(kPing);
  auto pong = participant.reader(kPong);
  vantage::dds::testing::ChildProcess echo(VANTAGE_DDS_PEER,
                                           {"echo", "--domain", std::to_string(domain), "--profile", profile});
  if (!ping.wait_for_matched(1, 30s) || !pong.wait_for_matched(1, 30s)) {
    std::printf("%s: echo process did not match:\n%s\n", profile.c_str(), echo.output().c_str());
    return {};
  }
  RangeImage image = vantage::dds::testing::pattern_image(42, 0);
  std::vector<double> one_way_us;
  one_way_us.reserve(static_cast<std::size_t>(samples));
  for (int i = 1; i <= warmup + samples; ++i) {
    image.request_id(static_cast<std::uint64_t>(i));
    image.header().scan_sequence(static_cast<std::uint64_t>(i));
    const auto start = Clock::now();
    // As in the echo, a refused write is tried again (the time counts).
    if (!vantage::dds::testing::write_retrying(ping, image)) {
      std::printf("%s: write %d failed 5 times\n", profile.c_str(), i);
      return {};
    }
    bool back = false;
    int resent = 0;
    while (!back) {
      // Discovery is not symmetric: the echo's pong writer may not know this reader yet when the
      // first pings arrive (VOLATILE: its replies are then not kept). A warm-up ping is sent again.
      auto reply = pong.wait_take(i <= warmup ? 1s : 5s);
      if (!reply && i <= warmup && resent < 5) {
        ++resent;
        if (!ping.write(image)) return {};
        continue;
      }
      if (!reply) {
        std::printf("%s: no echo for sample %d within 5 s (echo matched %zu, pongs taken %llu)\n%s\n", profile.c_str(), i,
                    ping.matched(), static_cast<unsigned long long>(pong.accepted_count()), echo.output().c_str());
        return {};
      }
      back = reply->request_id() == static_cast<std::uint64_t>(i);
    }
    const double rtt_us = std::chrono::duration<double, std::micro>(Clock::now() - start).count();
    if (i > warmup) one_way_us.push_back(rtt_us / 2.0);
  }
  echo.signal(SIGTERM);
  echo.wait(10s);
  return one_way_us;
}

double reference_us(const std::string& profile) {
  if (profile == "vantage.udp") return 190.0;
  return 100.0;  // shared memory (vantage.shm, and vantage.local which picks it on one host)
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"One-way latency of a 256x256 range image between two processes"};
  int samples = 1000;
  int warmup = 20;
  // vantage.shm (shared memory alone) is left out by default: on this loaded 2-core machine it lost
  // samples and stalled writers within a few hundred round trips (docs/architecture.md).
  std::vector<std::string> profiles{"vantage.local", "vantage.udp"};
  app.add_option("--samples", samples, "round trips measured per profile (>= 200 for a p99)");
  app.add_option("--warmup", warmup, "round trips discarded first");
  app.add_option("--profiles", profiles, "participant profiles")->delimiter(',');
  CLI11_PARSE(app, argc, argv);

  // What validation alone costs per image (it is inside every one-way figure, at the receiver).
  const RangeImage image = vantage::dds::testing::pattern_image(42, 0);
  // Thread CPU time, not wall time: on a loaded machine the wall clock also counts waiting for a core.
  auto cpu_now_us = [] {
    timespec ts{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return static_cast<double>(ts.tv_sec) * 1e6 + static_cast<double>(ts.tv_nsec) * 1e-3;
  };
  const double v0 = cpu_now_us();
  int valid = 0;
  for (int i = 0; i < 100; ++i) valid += vantage::dds::validate(image).has_value() ? 1 : 0;
  const double validate_us = (cpu_now_us() - v0) / 100.0;

  std::printf("One-way latency of a 256x256 RangeImage (%zu bytes serialised), two processes, RTT/2\n",
              static_cast<std::size_t>(RangeImage::getCdrSerializedSize(image)));
  std::printf("%-15s %8s %12s %12s %12s %12s %14s %8s\n", "profile", "samples", "median_us", "p99_us", "min_us",
              "max_us", "reference_us", "ratio");
  bool ok = valid == 100;
  int domain = vantage::dds::test_domain_id();
  for (const auto& profile : profiles) {
    // A domain per profile: nothing left over from the previous run can match.
    const Stats s = summarise(run_profile(profile, domain, samples, warmup));
    domain = domain >= 229 ? 100 : domain + 1;
    if (s.samples == 0) {
      ok = false;
      continue;
    }
    std::printf("%-15s %8zu %12.1f %12.1f %12.1f %12.1f %14.1f %8.2f\n", profile.c_str(), s.samples, s.median_us,
                s.p99_us, s.min_us, s.max_us, reference_us(profile), s.median_us / reference_us(profile));
  }
  std::printf("validate(RangeImage) alone: %.1f us CPU per image (included above, once per hop)\n", validate_us);
  std::printf("ratio = median / reference (figures.md: Fast DDS 2.9.1, 256 KB, ~0.1 ms SHM, ~0.19 ms UDP)\n");
  return ok ? 0 : 1;
}
