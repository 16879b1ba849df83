// link_emulator: the network link between two test "hosts" (network namespaces), in user space,
// with the faults a lab's network has: a fixed one-way delay, random packet loss, and partitions.
// This kernel has no netem (nor any tc classifier or action), so the link is two TUN devices and
// this process copies IP packets between them, delaying and dropping as told.
//
//   link_emulator --dev-a tA --dev-b tB [--delay-ms 50] [--loss 0.01] [--seed 1]
//                 [--partition-s 5] --stats FILE [--ready FILE]
//
// It creates the two TUN devices (they vanish when it exits, however it exits); the caller moves
// each into its namespace and gives it its address (tests/multihost/netns.sh). SIGUSR1 starts a
// partition of --partition-s seconds (nothing passes either way); SIGTERM/SIGINT end it. The
// stats file (JSON, rewritten every second and at the end) counts packets and IP bytes per
// direction: forwarded, lost to --loss, lost to partitions. At the end --traffic FILE gets what
// crossed by DDS topic (rtps_meter.hpp), one tab-separated line per direction and topic.
// --capture FILE writes every packet delivered across the link to a pcap file (raw IPv4, readable
// by tcpdump -r): what an eavesdropper on the cell's network would see.

#include <fcntl.h>
#include <linux/if.h>
#include <linux/if_tun.h>
#include <poll.h>
#include <signal.h>
#include <sys/ioctl.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <array>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <deque>
#include <fmt/format.h>
#include <fstream>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "rtps_meter.hpp"

namespace {

using Clock = std::chrono::steady_clock;

std::atomic<bool> g_stop{false};
std::atomic<int> g_partitions_asked{0};
extern "C" void on_stop(int) { g_stop = true; }
extern "C" void on_partition(int) { ++g_partitions_asked; }

int open_tun(const std::string& name) {
  const int fd = ::open("/dev/net/tun", O_RDWR | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) throw std::runtime_error(fmt::format("/dev/net/tun: {}", std::strerror(errno)));
  ifreq ifr{};
  ifr.ifr_flags = IFF_TUN | IFF_NO_PI;
  std::snprintf(ifr.ifr_name, IFNAMSIZ, "%s", name.c_str());
  if (::ioctl(fd, TUNSETIFF, &ifr) < 0) {
    ::close(fd);
    throw std::runtime_error(fmt::format("TUNSETIFF {}: {}", name, std::strerror(errno)));
  }
  return fd;
}

struct Direction {
  std::string name;  // "a_to_b"
  int from = -1, to = -1;
  std::deque<std::pair<Clock::time_point, std::vector<std::uint8_t>>> queue;
  std::uint64_t packets = 0, bytes = 0, lost_packets = 0, lost_bytes = 0, cut_packets = 0, cut_bytes = 0;
  std::uint64_t multicast_packets = 0;  // UDP to 224.0.0.0/4: none when discovery goes through the server
};

// A classic pcap file of raw IPv4 packets (LINKTYPE_RAW), little endian.
class PcapWriter {
 public:
  explicit PcapWriter(const std::string& file) : out_(file, std::ios::binary) {
    if (!out_) throw std::runtime_error(fmt::format("{}: cannot write the capture", file));
    const std::uint32_t magic = 0xa1b2c3d4, snaplen = 65535, linktype = 101;
    const std::uint16_t major = 2, minor = 4;
    const std::int32_t zone = 0;
    const std::uint32_t sigfigs = 0;
    put(magic), put(major), put(minor), put(zone), put(sigfigs), put(snaplen), put(linktype);
  }
  void packet(std::span<const std::uint8_t> p, std::chrono::system_clock::time_point when) {
    const auto us = std::chrono::duration_cast<std::chrono::microseconds>(when.time_since_epoch()).count();
    const auto length = static_cast<std::uint32_t>(p.size());
    put(static_cast<std::uint32_t>(us / 1000000)), put(static_cast<std::uint32_t>(us % 1000000)), put(length), put(length);
    out_.write(reinterpret_cast<const char*>(p.data()), static_cast<std::streamsize>(p.size()));
  }

 private:
  template <typename T>
  void put(T v) { out_.write(reinterpret_cast<const char*>(&v), sizeof v); }
  std::ofstream out_;
};

double since_s(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"A delaying, lossy, partitionable link between two TUN devices (tests/multihost)"};
  std::string dev_a, dev_b, stats_file, ready_file, traffic_file, capture_file;
  double delay_ms = 0.0, loss = 0.0, partition_s = 5.0;
  unsigned seed = 1;
  app.add_option("--dev-a", dev_a, "first TUN device to create")->required();
  app.add_option("--dev-b", dev_b, "second TUN device to create")->required();
  app.add_option("--delay-ms", delay_ms, "one-way delay, ms")->check(CLI::Range(0.0, 10000.0));
  app.add_option("--loss", loss, "probability a packet is lost, each way")->check(CLI::Range(0.0, 1.0));
  app.add_option("--seed", seed, "seed of the losses");
  app.add_option("--partition-s", partition_s, "length of a partition (SIGUSR1 starts one), s")->check(CLI::Range(0.0, 600.0));
  app.add_option("--stats", stats_file, "JSON file of the link's counters")->required();
  app.add_option("--ready", ready_file, "written once both devices exist");
  app.add_option("--traffic", traffic_file, "tab-separated traffic by direction and DDS topic, written at the end");
  app.add_option("--capture", capture_file, "pcap file of every packet delivered across the link");
  CLI11_PARSE(app, argc, argv);

  struct sigaction stop {};
  stop.sa_handler = on_stop;
  sigaction(SIGTERM, &stop, nullptr);
  sigaction(SIGINT, &stop, nullptr);
  struct sigaction part {};
  part.sa_handler = on_partition;
  sigaction(SIGUSR1, &part, nullptr);

  std::array<Direction, 2> dirs;
  int fd_a = -1, fd_b = -1;
  std::optional<PcapWriter> capture;
  try {
    if (!capture_file.empty()) capture.emplace(capture_file);
    fd_a = open_tun(dev_a);
    fd_b = open_tun(dev_b);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "link_emulator: %s\n", e.what());
    return 2;
  }
  dirs[0].name = "a_to_b";
  dirs[0].from = fd_a;
  dirs[0].to = fd_b;
  dirs[1].name = "b_to_a";
  dirs[1].from = fd_b;
  dirs[1].to = fd_a;
  if (!ready_file.empty()) std::ofstream(ready_file) << "ready\n";

  const auto t0 = Clock::now();
  const auto delay = std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double, std::milli>(delay_ms));
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  int partitions_started = 0;
  std::vector<std::pair<double, double>> partitions;  // start, end (s since start)
  Clock::time_point partition_end = t0;
  bool partitioned = false;
  auto next_stats = Clock::now();

  const auto write_stats = [&] {
    std::string json = fmt::format("{{\"delay_ms\": {}, \"loss\": {}, \"elapsed_s\": {:.3f}, \"partitions\": [", delay_ms,
                                   loss, since_s(t0));
    for (std::size_t i = 0; i < partitions.size(); ++i)
      json += fmt::format("{}[{:.3f}, {:.3f}]", i ? ", " : "", partitions[i].first, partitions[i].second);
    json += "]";
    for (const auto& d : dirs)
      json += fmt::format(", \"{}\": {{\"packets\": {}, \"bytes\": {}, \"lost_packets\": {}, \"lost_bytes\": {}, "
                          "\"partition_packets\": {}, \"partition_bytes\": {}, \"multicast_packets\": {}}}",
                          d.name, d.packets, d.bytes, d.lost_packets, d.lost_bytes, d.cut_packets, d.cut_bytes,
                          d.multicast_packets);
    json += "}\n";
    const std::string tmp = stats_file + ".tmp";
    std::ofstream(tmp) << json;
    std::rename(tmp.c_str(), stats_file.c_str());
  };

  vantage::linkmeter::RtpsMeter meter;
  std::vector<std::uint8_t> buffer(65536);
  while (!g_stop) {
    const auto now = Clock::now();
    if (g_partitions_asked > partitions_started) {
      partitions_started = g_partitions_asked;
      partitioned = true;
      partition_end = now + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(partition_s));
      partitions.emplace_back(since_s(t0), since_s(t0) + partition_s);
      std::fprintf(stderr, "link_emulator: %.3f s: partition for %.1f s\n", since_s(t0), partition_s);
    }
    if (partitioned && now >= partition_end) {
      partitioned = false;
      std::fprintf(stderr, "link_emulator: %.3f s: partition over\n", since_s(t0));
    }
    // Release what is due (a fixed delay keeps each queue in time order).
    auto wake = now + std::chrono::milliseconds(200);
    for (auto& d : dirs) {
      while (!d.queue.empty() && d.queue.front().first <= now) {
        const auto& p = d.queue.front().second;
        meter.delivered(&d == &dirs[0] ? 0 : 1, p, std::chrono::system_clock::now());
        if (capture) capture->packet(p, std::chrono::system_clock::now());
        // A full device queue drops the packet, as a congested link would.
        if (::write(d.to, p.data(), p.size()) < 0 && errno != EAGAIN) {
          if (errno != EIO) std::fprintf(stderr, "link_emulator: write %s: %s\n", d.name.c_str(), std::strerror(errno));
        }
        d.queue.pop_front();
      }
      if (!d.queue.empty()) wake = std::min(wake, d.queue.front().first);
    }
    if (partitioned) wake = std::min(wake, partition_end);
    if (now >= next_stats) {
      write_stats();
      next_stats = now + std::chrono::seconds(1);
    }
    wake = std::min(wake, next_stats);
    const int timeout_ms =
        static_cast<int>(std::max<long>(0, std::chrono::duration_cast<std::chrono::milliseconds>(wake - now).count()));
    std::array<pollfd, 2> fds{{{fd_a, POLLIN, 0}, {fd_b, POLLIN, 0}}};
    const int n = ::poll(fds.data(), fds.size(), timeout_ms == 0 && wake > now ? 1 : timeout_ms);
    if (n < 0) {
      if (errno == EINTR) continue;
      std::fprintf(stderr, "link_emulator: poll: %s\n", std::strerror(errno));
      break;
    }
    bool gone = false;
    for (std::size_t i = 0; i < dirs.size(); ++i) {
      if ((fds[i].revents & (POLLERR | POLLHUP | POLLNVAL)) != 0) gone = true;
      if ((fds[i].revents & POLLIN) == 0) continue;
      auto& d = dirs[i];
      for (;;) {
        const ssize_t got = ::read(d.from, buffer.data(), buffer.size());
        if (got <= 0) break;
        const auto size = static_cast<std::uint64_t>(got);
        const std::span<const std::uint8_t> packet(buffer.data(), size);
        // (IGMP membership reports, which the kernel sends for the groups Fast DDS joins, are not DDS traffic.)
        if (size >= 20 && (buffer[0] >> 4) == 4 && buffer[9] == 17 && (buffer[16] & 0xf0) == 0xe0) ++d.multicast_packets;
        if (partitioned) {
          ++d.cut_packets;
          d.cut_bytes += size;
          meter.dropped(static_cast<int>(i), packet);
        } else if (loss > 0.0 && uniform(rng) < loss) {
          ++d.lost_packets;
          d.lost_bytes += size;
          meter.dropped(static_cast<int>(i), packet);
        } else {
          ++d.packets;
          d.bytes += size;
          d.queue.emplace_back(Clock::now() + delay, std::vector<std::uint8_t>(buffer.begin(), buffer.begin() + got));
        }
      }
    }
    if (gone) {  // a device was deleted (its namespace went): nothing more can cross
      std::fprintf(stderr, "link_emulator: %.3f s: a device is gone: stopping\n", since_s(t0));
      break;
    }
  }
  write_stats();
  meter.flush();
  if (!traffic_file.empty()) {
    std::ofstream out(traffic_file);
    out << "direction\ttopic\tdata_datagrams\tdata_bytes\tcontrol_datagrams\tcontrol_bytes\tsamples\tlatency_median_ms"
           "\tlatency_p95_ms\tlatency_max_ms\n";
    for (int k = 0; k < 2; ++k) {
      for (const auto& [topic, t] : meter.topics(k)) {
        auto lat = t.latency_ms;
        std::sort(lat.begin(), lat.end());
        const auto at = [&](double q) { return lat.empty() ? 0.0 : lat[static_cast<std::size_t>(q * (lat.size() - 1))]; };
        out << fmt::format("{}\t{}\t{}\t{}\t{}\t{}\t{}\t{:.2f}\t{:.2f}\t{:.2f}\n", dirs[k].name, topic, t.data_datagrams,
                           t.data_bytes, t.control_datagrams, t.control_bytes, t.samples, at(0.5), at(0.95),
                           lat.empty() ? 0.0 : lat.back());
      }
    }
  }
  ::close(fd_a);
  ::close(fd_b);
  return 0;
}
