// The recorder under load: this process publishes 256x256 range images at --rate Hz for --seconds,
// plus map deltas and model updates of a run's sizes, into vantage_record (its own process, every
// topic subscribed); then stops it with SIGINT and reads the file back. Prints the messages lost
// (recorded vs sent, per topic; must be 0, else the exit code is 1), the recorder's CPU per
// message (getrusage of the child) and the MB/s it wrote. Every recorded payload is compared,
// byte for byte, with what the generated type serializes.
//
//   recorder_bench [--seconds 10] [--rate 100] [--delta-kb 64] [--delta-rate 10] [--model-points 6000]

#include <signal.h>
#include <sys/resource.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <map>
#include <thread>

#include <fastdds/rtps/common/SerializedPayload.h>

#include "support/child_process.hpp"
#include "support/test_images.hpp"
#include "support/write_retrying.hpp"
#include "vantage/dds/convert.hpp"
#include "vantage/dds/domain.hpp"
#include "vantage/dds/types.hpp"
#include "vantage/mcap/reader.hpp"

namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;
using namespace vantage;

template <typename T>
std::vector<std::byte> serialized(const T& sample) {
  typename dds::TypeSupportOf<T>::PubSub type;
  T copy = sample;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(type.getSerializedSizeProvider(&copy)());
  type.serialize(&copy, &payload);
  const auto* begin = reinterpret_cast<const std::byte*>(payload.data);
  return {begin, begin + payload.length};
}

msg::MapDelta make_delta(std::uint64_t base, std::size_t bytes) {
  msg::MapDelta m;
  m.header(dds::make_header("bench", base, "world"));
  m.base_version(base);
  m.new_version(base + 1);
  m.encoding(msg::kMapEncodingVmd1);
  m.change_count(static_cast<std::uint32_t>(bytes / 6));
  std::vector<std::uint8_t> payload(bytes);
  std::uint32_t x = static_cast<std::uint32_t>(base) * 2654435761u;
  for (auto& b : payload) {  // zstd-compressed voxel changes: incompressible bytes
    x ^= x << 13, x ^= x >> 17, x ^= x << 5;
    b = static_cast<std::uint8_t>(x);
  }
  m.payload(payload);
  return m;
}

msg::ModelUpdate make_model_update(std::uint64_t version, std::size_t points) {
  msg::ModelUpdate m;
  m.header(dds::make_header("bench", version, "world"));
  m.base_model_version(version - 1);
  m.model_version(version);
  std::vector<msg::ModelPoint> p(points);
  for (std::size_t i = 0; i < points; ++i) {
    p[i].id(static_cast<std::uint32_t>(version * points + i));
    const float t = static_cast<float>(i) * 1e-3f;
    p[i].position_m({0.4f + 0.05f * std::sin(t), 0.05f * std::cos(t * 1.3f), 0.2f + 1e-5f * static_cast<float>(i)});
    p[i].normal({0.0f, 0.6f, 0.8f});
  }
  m.points(p);
  return m;
}

// CPU time of a live process so far (utime + stime from /proc, clock-tick resolution).
double process_cpu_s(int pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/stat");
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const auto close = text.rfind(')');  // the command name may hold spaces
  if (close == std::string::npos) return 0.0;
  std::istringstream fields(text.substr(close + 2));
  std::string field;
  double utime = 0, stime = 0;
  for (int i = 3; i <= 15 && fields >> field; ++i) {  // field 3 is the state; 14 utime, 15 stime
    if (i == 14) utime = std::stod(field);
    if (i == 15) stime = std::stod(field);
  }
  return (utime + stime) / static_cast<double>(sysconf(_SC_CLK_TCK));
}

double children_cpu_s() {
  rusage usage{};
  getrusage(RUSAGE_CHILDREN, &usage);
  return static_cast<double>(usage.ru_utime.tv_sec + usage.ru_stime.tv_sec) +
         1e-6 * static_cast<double>(usage.ru_utime.tv_usec + usage.ru_stime.tv_usec);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"vantage_record under a 100 Hz range-image stream plus map and model traffic"};
  double seconds = 10.0, rate_hz = 100.0, delta_rate_hz = 10.0;
  int delta_kb = 64, model_points = 6000;
  std::string compression = "zstd";
  app.add_option("--seconds", seconds, "how long to publish")->capture_default_str();
  app.add_option("--rate", rate_hz, "range images per second")->capture_default_str();
  app.add_option("--delta-kb", delta_kb, "map delta payload size")->capture_default_str();
  app.add_option("--delta-rate", delta_rate_hz, "map deltas and model updates per second")->capture_default_str();
  app.add_option("--model-points", model_points, "points per model update")->capture_default_str();
  app.add_option("--compression", compression, "the recorder's chunk compression")->capture_default_str();
  CLI11_PARSE(app, argc, argv);

  const int domain = dds::test_domain_id();
  const fs::path file = fs::temp_directory_path() / ("recorder_bench_" + std::to_string(::getpid()) + ".mcap");
  dds::Participant participant(dds::ParticipantOptions().with_name("bench").with_domain(domain));
  auto images = participant.writer(dds::topics::kRangeImage);
  auto deltas = participant.writer(dds::topics::kMapDelta);
  auto models = participant.writer(dds::topics::kModelUpdate);

  dds::testing::ChildProcess recorder(VANTAGE_RECORD, {"--domain", std::to_string(domain), "--file", file.string(),
                                                       "--compression", compression});
  if (!recorder.wait_for_output("ready", 30s) || !images.wait_for_matched(1, 10s) || !deltas.wait_for_matched(1, 10s) ||
      !models.wait_for_matched(1, 10s)) {
    std::fprintf(stderr, "recorder_bench: the recorder did not start or match:\n%s\n", recorder.output().c_str());
    return 2;
  }
  // A few distinct images (every REP 117 special value, noisy ranges), reused with new headers.
  std::vector<msg::RangeImage> pattern;
  for (std::uint32_t i = 0; i < 8; ++i) pattern.push_back(dds::testing::pattern_image(i + 1, 0));

  std::map<std::string, std::vector<std::vector<std::byte>>> sent;
  std::uint64_t sent_bytes = 0, failed_writes = 0;
  const auto record_sent = [&](std::string_view topic, std::vector<std::byte> bytes) {
    sent_bytes += bytes.size();
    sent[std::string(topic)].push_back(std::move(bytes));
  };
  const auto n_images = static_cast<std::uint64_t>(seconds * rate_hz + 0.5);
  const auto image_period = std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(1.0 / rate_hz));
  const auto every = std::max<std::uint64_t>(1, static_cast<std::uint64_t>(rate_hz / delta_rate_hz + 0.5));
  const double cpu_at_start_s = process_cpu_s(recorder.pid());  // start-up (discovery, readers) left out
  const auto start = Clock::now();
  for (std::uint64_t i = 1; i <= n_images; ++i) {
    std::this_thread::sleep_until(start + image_period * static_cast<std::int64_t>(i - 1));
    msg::RangeImage& image = pattern[i % pattern.size()];
    image.header().scan_sequence(i);
    image.request_id(i);
    if (dds::testing::write_retrying(images, image)) record_sent(dds::topics::kRangeImage.name, serialized(image));
    else ++failed_writes;
    if (i % every == 0) {
      const auto d = make_delta(i, static_cast<std::size_t>(delta_kb) << 10);
      if (deltas.write(d)) record_sent(dds::topics::kMapDelta.name, serialized(d));
      else ++failed_writes;
      const auto u = make_model_update(i, static_cast<std::size_t>(model_points));
      if (models.write(u)) record_sent(dds::topics::kModelUpdate.name, serialized(u));
      else ++failed_writes;
    }
  }
  const double publish_s = std::chrono::duration<double>(Clock::now() - start).count();
  // Acknowledged = in the recorder's queue; then SIGINT writes the rest and the summary.
  const bool acked = images.wait_for_acknowledgments(30s) && deltas.wait_for_acknowledgments(30s) &&
                     models.wait_for_acknowledgments(30s);
  recorder.signal(SIGINT);
  const int code = recorder.wait(60s);
  const double cpu_s = children_cpu_s();
  if (code != 0) {
    std::fprintf(stderr, "recorder_bench: the recorder exited with %d:\n%s\n", code, recorder.output().c_str());
    return 2;
  }

  auto reader = mcap::Reader::open(file);
  if (!reader) {
    std::fprintf(stderr, "recorder_bench: %s\n", reader.error().describe().c_str());
    return 2;
  }
  std::map<std::string, std::uint64_t> recorded, mismatched;
  std::map<std::string, std::size_t> next;
  std::uint64_t messages = 0;
  auto read = reader->read_messages([&](const mcap::MessageView& m) {
    ++messages;
    const std::string& topic = reader->channels().at(m.channel_id).topic;
    const auto it = sent.find(topic);
    if (it == sent.end()) return true;  // the recorder's own heartbeat
    ++recorded[topic];
    const std::size_t k = next[topic]++;
    if (k >= it->second.size() || !std::equal(m.data.begin(), m.data.end(), it->second[k].begin(), it->second[k].end()))
      ++mismatched[topic];
    return true;
  });
  if (!read) {
    std::fprintf(stderr, "recorder_bench: %s\n", read.error().describe().c_str());
    return 2;
  }
  const double file_mb = static_cast<double>(fs::file_size(file)) / 1e6;
  std::printf("recorder_bench: %.1f s at %.0f Hz of %ux%u range images, a %d KB map delta and a %d-point model update "
              "%.0f times a second (compression %s)\n",
              publish_s, rate_hz, pattern[0].width(), pattern[0].height(), delta_kb, model_points, delta_rate_hz,
              compression.c_str());
  std::printf("%-30s %8s %9s %6s %10s\n", "topic", "sent", "recorded", "lost", "mismatched");
  std::uint64_t lost = 0, bad = 0, total_sent = 0;
  for (const auto& [topic, payloads] : sent) {
    const std::uint64_t r = recorded[topic], s = payloads.size();
    lost += s > r ? s - r : 0;
    bad += mismatched[topic];
    total_sent += s;
    std::printf("%-30s %8llu %9llu %6llu %10llu\n", topic.c_str(), static_cast<unsigned long long>(s),
                static_cast<unsigned long long>(r), static_cast<unsigned long long>(s > r ? s - r : 0),
                static_cast<unsigned long long>(mismatched[topic]));
  }
  std::printf("messages lost: %llu of %llu (failed writes %llu, all acknowledged: %s)\n",
              static_cast<unsigned long long>(lost), static_cast<unsigned long long>(total_sent),
              static_cast<unsigned long long>(failed_writes), acked ? "yes" : "no");
  const double stream_cpu_s = cpu_s - cpu_at_start_s;
  std::printf("recorder CPU: %.3f s from the first message to its exit for %llu messages = %.1f us per message, "
              "%.1f %% of one core while publishing (%.3f s more before it: start-up and discovery)\n",
              stream_cpu_s, static_cast<unsigned long long>(messages),
              1e6 * stream_cpu_s / static_cast<double>(std::max<std::uint64_t>(1, messages)), 100.0 * stream_cpu_s / publish_s,
              cpu_at_start_s);
  std::printf("written: %.1f MB file for %.1f MB of payload (ratio %.2f): %.1f MB/s to disk, %.1f MB/s of payload\n",
              file_mb, static_cast<double>(sent_bytes) / 1e6, file_mb / (static_cast<double>(sent_bytes) / 1e6),
              file_mb / publish_s, static_cast<double>(sent_bytes) / 1e6 / publish_s);
  fs::remove(file);
  return lost == 0 && bad == 0 && failed_writes == 0 ? 0 : 1;
}
