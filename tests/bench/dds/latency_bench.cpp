// One-way latency of a full 256x256 range image (262 KB of ranges) between two processes on this
// host: this process writes a ping, dds_peer echoes it back, one-way = RTT / 2. Per participant
// profile (shared memory, shared memory + UDP, UDP loopback), median / p99 / min / max over
// --samples round trips, beside the reference figures of ../shared/docs/figures.md (Fast DDS
// 2.9.1 on a similar machine: ~0.1 ms on shared memory with a 32 MB segment, ~0.19 ms on UDP
// loopback with 4 MB socket buffers). The RTT includes what every node pays: serialisation, the
// transport, deserialisation and Reader<T>'s validation of all 65,536 values at both ends.
// Each profile runs plain and secured (DDS Security: PKI-DH, access control, AES-GCM on every
// submessage and payload, docs/security.md), side by side, with a CA made for this run; then the
// throughput of range images one way (sensor -> mapping identities), written back to back until
// every one is acknowledged.
//
//   dds_latency_bench [--samples 1000] [--stream 200] [--profiles vantage.local,vantage.udp[,vantage.shm]] [--no-secure]

#include <algorithm>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <string>
#include <thread>
#include <vector>

#include <CLI/CLI.hpp>
#include <unistd.h>

#include "support/child_process.hpp"
#include "support/test_images.hpp"
#include "support/write_retrying.hpp"
#include "vantage/dds/domain.hpp"
#include "vantage/dds/participant.hpp"
#include "vantage/dds/topics.hpp"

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
// `security`: the identities folder (empty: plain DDS).
std::vector<double> run_profile(const std::string& profile, int domain, int samples, int warmup,
                                const std::filesystem::path& security) {
  Participant participant(ParticipantOptions().with_name("latency_bench").with_domain(domain).with_profile(profile)
                              .with_security_dir(security.empty() ? "" : (security / "test_ping").string()));
  auto ping = participant.writer(kPing);
  auto pong = participant.reader(kPong);
  std::vector<std::string> args = {"echo", "--domain", std::to_string(domain), "--profile", profile};
  if (!security.empty()) args.insert(args.end(), {"--security-dir", (security / "test_echo").string()});
  vantage::dds::testing::ChildProcess echo(VANTAGE_DDS_PEER, args);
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

// Images per second, one way: `count` images written back to back (the KEEP_ALL history blocks
// the writer when full), timed until every one is acknowledged; the peer checks each bit for bit.
// 0 on failure (the reason printed).
double run_stream(const std::string& profile, int domain, int count, const std::filesystem::path& security) {
  Participant participant(ParticipantOptions().with_name("stream_bench").with_domain(domain).with_profile(profile)
                              .with_security_dir(security.empty() ? "" : (security / "sensor_sim").string()));
  auto writer = participant.writer(vantage::dds::topics::kRangeImage);
  std::vector<std::string> args = {"receive-image", "--domain", std::to_string(domain), "--profile", profile,
                                   "--seed", "5", "--count", std::to_string(count)};
  if (!security.empty()) args.insert(args.end(), {"--security-dir", (security / "mapping").string()});
  vantage::dds::testing::ChildProcess receiver(VANTAGE_DDS_PEER, args);
  std::vector<RangeImage> images;
  for (int i = 1; i <= count; ++i) images.push_back(vantage::dds::testing::pattern_image(5 + static_cast<std::uint32_t>(i), i));
  // The receiver's reader matched by the writer is not enough: it must also match the writer.
  if (!receiver.wait_for_output("ready", 30s) || !writer.wait_for_matched(1, 30s)) {
    std::printf("%s: receiver did not match:\n%s\n", profile.c_str(), receiver.output().c_str());
    return 0;
  }
  std::this_thread::sleep_for(1s);
  const auto start = Clock::now();
  for (const auto& image : images) {
    if (!vantage::dds::testing::write_retrying(writer, image)) {
      std::printf("%s: a stream write failed 5 times\n", profile.c_str());
      return 0;
    }
  }
  if (!writer.wait_for_acknowledgments(60s)) {
    std::printf("%s: the stream was not acknowledged within 60 s\n", profile.c_str());
    return 0;
  }
  const double seconds = std::chrono::duration<double>(Clock::now() - start).count();
  if (receiver.wait(30s) != 0) {
    std::printf("%s: the receiver failed:\n%s\n", profile.c_str(), receiver.output().c_str());
    return 0;
  }
  return count / seconds;
}

// A CA and the bench's identities for this run (make_identities.sh --test), in a temp folder.
std::filesystem::path make_bench_identities() {
  const auto dir = std::filesystem::temp_directory_path() / ("vantage-bench-security-" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  const std::string command = "'" VANTAGE_SOURCE_DIR "/deploy/security/make_identities.sh' '" + dir.string() +
                              "' --bin '" VANTAGE_BIN_DIR "' --days 1 --test --identity test_ping --identity test_echo "
                              "--identity sensor_sim --identity mapping > '" + dir.string() + ".log' 2>&1";
  if (std::system(command.c_str()) != 0) {
    std::printf("make_identities.sh failed (%s.log)\n", dir.string().c_str());
    return {};
  }
  return dir;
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
  int stream = 200;
  bool no_secure = false;
  app.add_option("--stream", stream, "images sent one way per profile for the throughput (0: none)");
  app.add_flag("--no-secure", no_secure, "plain DDS only (no secured rows)");
  std::string security_dir;
  app.add_option("--security-dir", security_dir,
                 "identities made by make_identities.sh --test (default: a CA made for this run), e.g. to try another governance");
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
  const std::filesystem::path security = no_secure               ? std::filesystem::path()
                                         : !security_dir.empty() ? std::filesystem::path(security_dir)
                                                                 : make_bench_identities();
  if (!no_secure && security.empty()) return 1;
  std::vector<std::filesystem::path> modes = {std::filesystem::path()};
  if (!no_secure) modes.push_back(security);
  // A domain per run: nothing left over from the previous run can match.
  int domain = vantage::dds::test_domain_id();
  const auto next_domain = [&] { return domain = vantage::dds::reserve_domain_id(100, 130); };
  struct Row {
    std::string name;
    Stats latency;
    double images_per_s = 0;
  };
  std::vector<Row> rows;
  for (const auto& profile : profiles) {
    for (const auto& mode : modes) {
      Row row{profile + (mode.empty() ? "" : "+sec"), summarise(run_profile(profile, domain, samples, warmup, mode)), 0};
      next_domain();
      if (stream > 0) {
        row.images_per_s = run_stream(profile, domain, stream, mode);
        next_domain();
        if (row.images_per_s <= 0) ok = false;
      }
      if (row.latency.samples == 0) {
        ok = false;
        continue;
      }
      const Stats& s = row.latency;
      std::printf("%-15s %8zu %12.1f %12.1f %12.1f %12.1f %14.1f %8.2f\n", row.name.c_str(), s.samples, s.median_us,
                  s.p99_us, s.min_us, s.max_us, reference_us(profile), s.median_us / reference_us(profile));
      rows.push_back(row);
    }
  }
  if (stream > 0 || !no_secure) {
    std::printf("\nThroughput (%d images one way, until all acknowledged) and the cost of security "
                "(secured / plain, same profile, same run)\n", stream);
    std::printf("%-15s %10s %10s %16s %14s %12s %14s\n", "profile", "images/s", "MB/s", "median ratio", "p99 ratio",
                "throughput", "");
    for (const auto& row : rows) {
      const bool sec = row.name.ends_with("+sec");
      const Row* base = nullptr;
      for (const auto& other : rows)
        if (sec && other.name + "+sec" == row.name) base = &other;
      const double mb_s = row.images_per_s * static_cast<double>(RangeImage::getCdrSerializedSize(image)) / 1e6;
      if (base != nullptr && base->images_per_s > 0) {
        std::printf("%-15s %10.1f %10.1f %16.2f %14.2f %12.2f\n", row.name.c_str(), row.images_per_s, mb_s,
                    row.latency.median_us / base->latency.median_us, row.latency.p99_us / base->latency.p99_us,
                    row.images_per_s / base->images_per_s);
      } else {
        std::printf("%-15s %10.1f %10.1f %16s %14s %12s\n", row.name.c_str(), row.images_per_s, mb_s, "", "", "");
      }
    }
  }
  if (!security.empty() && security_dir.empty()) {
    std::filesystem::remove_all(security);
    std::filesystem::remove(security.string() + ".log");
  }
  std::printf("validate(RangeImage) alone: %.1f us CPU per image (included above, once per hop)\n", validate_us);
  std::printf("ratio = median / reference (figures.md: Fast DDS 2.9.1, 256 KB, ~0.1 ms SHM, ~0.19 ms UDP)\n");
  return ok ? 0 : 1;
}
