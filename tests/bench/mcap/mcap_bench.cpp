// vantage::mcap throughput: N 256x256 range images (the payload size of a serialised RangeImage,
// 262 KB, with smooth ranges, 1 mm noise and the cone's NaN corners) written with each compression,
// then read back in log-time order, with CPU time per message and MB/s. --check asserts the read
// gives back every message byte for byte (never the times).
//
//   mcap_bench [--messages 1000] [--check] [--dir /tmp]
#include <sys/resource.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "vantage/mcap/mcap.hpp"

namespace {

using namespace vantage::mcap;

double cpu_s() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_utime.tv_sec + u.ru_stime.tv_sec + 1e-6 * (u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}
double wall_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

/// A range image's bytes: a 4-byte CDR header, ~200 bytes of fields, 65536 floats.
std::vector<std::byte> image(std::mt19937& rng, int k) {
  constexpr int n = 256;
  std::vector<std::byte> out(4 + 200 + 4 * n * n);
  std::normal_distribution<float> noise(0.0f, 0.001f);
  auto* r = reinterpret_cast<float*>(out.data() + 204);
  for (int v = 0; v < n; ++v) {
    for (int u = 0; u < n; ++u) {
      const float x = (u - 127.5f) / 127.5f;
      const float y = (v - 127.5f) / 127.5f;
      const bool in_cone = x * x + y * y <= 1.0f;
      r[v * n + u] = in_cone ? 0.8f + 0.2f * std::sin(3 * x + 0.01f * k) * std::cos(2 * y) + noise(rng)
                             : std::numeric_limits<float>::quiet_NaN();
    }
  }
  std::memcpy(out.data(), &k, sizeof k);
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  int messages = 1000;
  bool check = false;
  std::filesystem::path dir = std::filesystem::temp_directory_path();
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--messages" && i + 1 < argc) messages = std::stoi(argv[++i]);
    else if (a == "--check") check = true;
    else if (a == "--dir" && i + 1 < argc) dir = argv[++i];
    else {
      std::fprintf(stderr, "usage: mcap_bench [--messages N] [--check] [--dir DIR]\n");
      return 2;
    }
  }
  // A pool of distinct images, so compression sees fresh noise (cycled for long runs).
  std::mt19937 rng(1);
  std::vector<std::vector<std::byte>> pool;
  for (int k = 0; k < std::min(messages, 50); ++k) pool.push_back(image(rng, k));
  const double payload_mb = messages * pool[0].size() / 1e6;

  std::printf("%d range images of %zu bytes (%.1f MB), 1 MiB chunks\n", messages, pool[0].size(), payload_mb);
  std::printf("%-6s %10s %8s %12s %12s %12s %12s\n", "codec", "file_MB", "ratio", "write_MB/s", "write_us/msg",
              "read_MB/s", "read_us/msg");
  bool ok = true;
  for (Compression c : {Compression::kNone, Compression::kLz4, Compression::kZstd}) {
    const auto path = dir / ("vantage_mcap_bench_" + std::to_string(::getpid()) + ".mcap");
    WriterOptions options;
    options.compression = c;
    auto writer = Writer::open(path, options);
    if (!writer) {
      std::fprintf(stderr, "%s\n", writer.error().message.c_str());
      return 1;
    }
    const auto channel = writer->add_channel(writer->add_schema("vantage::msg::RangeImage", "omgidl", {}), "images", "cdr");
    const double w0 = wall_s(), c0 = cpu_s();
    for (int i = 0; i < messages; ++i) {
      auto& p = pool[static_cast<std::size_t>(i) % pool.size()];
      std::memcpy(p.data(), &i, sizeof i);
      if (!writer->write(channel, static_cast<std::uint32_t>(i), 1'000'000'000ULL + i * 10'000'000ULL, 0, p)) return 1;
    }
    if (!writer->close()) return 1;
    const double w_wall = wall_s() - w0, w_cpu = cpu_s() - c0;
    const double file_mb = std::filesystem::file_size(path) / 1e6;

    auto reader = Reader::open(path);
    if (!reader) {
      std::fprintf(stderr, "%s\n", reader.error().message.c_str());
      return 1;
    }
    int seen = 0;
    const double r0 = wall_s(), rc0 = cpu_s();
    auto n = reader->read_messages([&](const MessageView& m) {
      if (check) {
        auto expect = pool[static_cast<std::size_t>(seen) % pool.size()];
        std::memcpy(expect.data(), &seen, sizeof seen);
        ok = ok && m.sequence == static_cast<std::uint32_t>(seen) && m.data.size() == expect.size() &&
             std::memcmp(m.data.data(), expect.data(), expect.size()) == 0;
      }
      ++seen;
      return true;
    });
    const double r_wall = wall_s() - r0, r_cpu = cpu_s() - rc0;
    ok = ok && n && *n == static_cast<std::uint64_t>(messages);
    if (check) ok = ok && verify(path).has_value();
    std::printf("%-6s %10.1f %8.2f %12.0f %12.0f %12.0f %12.0f\n",
                c == Compression::kNone ? "none" : c == Compression::kLz4 ? "lz4" : "zstd", file_mb,
                payload_mb / file_mb, payload_mb / w_wall, 1e6 * w_cpu / messages, payload_mb / r_wall,
                1e6 * r_cpu / messages);
    std::filesystem::remove(path);
  }
  std::printf("(us/msg are CPU time; MB/s are payload MB per wall second, page cache included)\n");
  if (check) std::printf("check: %s\n", ok ? "every message read back byte for byte" : "FAILED");
  return ok ? 0 : 1;
}
