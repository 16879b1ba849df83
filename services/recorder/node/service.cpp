#include "service.hpp"

#include <sys/resource.h>
#include <unistd.h>

#include <fmt/format.h>

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <regex>
#include <set>

#include "recorder_node.hpp"
#include "vantage/dds/wait_loop.hpp"
#include "vantage/logging/log.hpp"
#include "vantage/scene/scene.hpp"

#ifndef VANTAGE_VERSION
#define VANTAGE_VERSION "unknown"
#endif

namespace vantage::recorder::node {

namespace fs = std::filesystem;

vantage::node::CommonHelp Service::help() {
  return {.scene = "scene file or name: attached (with the robot's URDF and meshes), named in the metadata",
          .out = "run output folder: the recording goes to <out>/run.mcap (default: here)",
          .seed = "the run's seed, for the metadata",
          .deterministic = "the run is in deterministic mode, for the metadata",
          .scene_required = false};
}

void Service::add_flags(CLI::App& app) {
  app.add_option("--file", file, "recording file (overrides --out)");
  app.add_option("--method", method, "the run's view planner, for the metadata");
  app.add_option("--topics", topics, "record only these topics (default: every topic)");
  app.add_option("--compression", compression, "chunk compression")->check(CLI::IsMember({"zstd", "lz4", "none"}))->capture_default_str();
  app.add_option("--chunk-kb", chunk_kb, "chunk size")->check(CLI::Range(16, 65536))->capture_default_str();
  app.add_option("--flush-ms", flush_ms, "the longest a message waits in an unwritten chunk (what kill -9 may lose)")
      ->check(CLI::Range(10, 60000))
      ->capture_default_str();
  app.add_option("--queue-mb", queue_mb, "bound of the queue between DDS and the file; beyond it samples are dropped")
      ->check(CLI::Range(1, 16384))
      ->capture_default_str();
  app.add_option("--ready-file", ready_file, "created once every reader exists (the launcher waits for it)");
}

namespace {

std::string host_name() {
  char name[256] = {};
  if (gethostname(name, sizeof name - 1) != 0) return "unknown";
  return name;
}

double cpu_seconds() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return static_cast<double>(usage.ru_utime.tv_sec + usage.ru_stime.tv_sec) +
         1e-6 * static_cast<double>(usage.ru_utime.tv_usec + usage.ru_stime.tv_usec);
}

// The mesh files a URDF names (filename="..."), relative to its folder; package:// and absolute
// names are left out (they would not unpack beside the URDF).
std::vector<std::string> urdf_meshes(const fs::path& urdf) {
  std::ifstream in(urdf);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  static const std::regex kFilename(R"re(filename\s*=\s*"([^"]+)")re");
  std::set<std::string> names;
  for (auto it = std::sregex_iterator(text.begin(), text.end(), kFilename); it != std::sregex_iterator(); ++it) {
    const std::string name = (*it)[1].str();
    if (name.find("://") == std::string::npos && !fs::path(name).is_absolute()) names.insert(name);
  }
  return {names.begin(), names.end()};
}

// The run's metadata, and the scene, the URDF and its meshes as attachments: a recording that
// replays on another machine carries what it was made of.
void describe_run(Recording& recording, RunInfo info, const std::string& scene_arg) {
  std::vector<std::pair<fs::path, std::string>> attachments;  // file, attachment name
  if (!scene_arg.empty()) {
    const fs::path scene_file = scene::resolve_scene_path(scene_arg);
    const scene::SceneSetup setup = scene::load_scene_setup(scene_file);
    info.scene = setup.name;
    info.scene_file = scene_file.string();
    attachments.emplace_back(scene_file, "scene/" + scene_file.filename().string());
    if (setup.robot.urdf) {
      const fs::path urdf = *setup.robot.urdf;
      info.robot = urdf.filename().string();
      attachments.emplace_back(urdf, "robot/" + urdf.filename().string());
      for (const auto& mesh : urdf_meshes(urdf)) attachments.emplace_back(urdf.parent_path() / mesh, "robot/" + mesh);
    } else {
      info.robot = "builtin:" + setup.robot.builtin;
    }
  }
  if (auto ok = recording.write_run_info(info); !ok) throw ConfigError(ok.error().message);
  for (const auto& [source, name] : attachments) {
    const std::string ext = source.extension().string();
    const std::string media = ext == ".yaml" ? "application/yaml" : ext == ".urdf" ? "application/xml" : "model/stl";
    if (auto ok = recording.attach_file(source, name, media); !ok) logging::get("recorder")->warn("not attached: {}", ok.error().message);
  }
}

// The summary: counts into a Metadata record (a file cut by kill -9 has none), then the index;
// the per-topic and total figures on stdout. False when the file could not be closed.
bool finish(Recording& recording, const RecorderNode& service, const fs::path& path) {
  auto log = logging::get("recorder");
  const double cpu_s = cpu_seconds();
  const auto counts = service.counts();
  std::map<std::string, std::string> summary = {{"messages", std::to_string(recording.messages())},
                                                {"received", std::to_string(service.received())},
                                                {"dropped", std::to_string(service.dropped())},
                                                {"lost", std::to_string(service.lost())},
                                                {"cpu_s", fmt::format("{:.3f}", cpu_s)}};
  for (const auto& c : counts)
    if (c.dropped + c.lost > 0) summary["dropped_or_lost:" + c.topic] = std::to_string(c.dropped + c.lost);
  if (!service.failed()) {
    if (auto ok = recording.write_metadata("recorder", summary); !ok) log->error("{}", ok.error().message);
  }
  const auto closed = recording.close();
  if (!closed) log->error("closing {}: {}", path.string(), closed.error().message);
  for (const auto& c : recording.channel_counts()) {
    const auto it = std::find_if(counts.begin(), counts.end(), [&](const auto& t) { return t.topic == c.topic; });
    const std::uint64_t missed = it == counts.end() ? 0 : it->dropped + it->lost;
    if (c.messages == 0 && missed == 0) continue;
    std::printf("recorder:   %-32s %8llu messages %10.2f MB%s\n", c.topic.c_str(), static_cast<unsigned long long>(c.messages),
                static_cast<double>(c.bytes) / 1e6,
                missed == 0 ? "" : fmt::format(", {} dropped, {} lost", it->dropped, it->lost).c_str());
  }
  const std::uint64_t n = recording.messages();
  std::printf("recorder: %llu messages (%.2f MB of payload) in %s (%.2f MB, %llu chunks), %llu dropped, %llu lost, "
              "CPU %.3f s (%.1f us per message)\n",
              static_cast<unsigned long long>(n), static_cast<double>(recording.payload_bytes()) / 1e6, path.string().c_str(),
              static_cast<double>(fs::file_size(path)) / 1e6, static_cast<unsigned long long>(recording.chunks_written()),
              static_cast<unsigned long long>(service.dropped()), static_cast<unsigned long long>(service.lost()), cpu_s,
              n > 0 ? 1e6 * cpu_s / static_cast<double>(n) : 0.0);
  std::fflush(stdout);
  return closed.has_value();
}

}  // namespace

int Service::run(const vantage::node::CommonOptions& common) {
  auto log = logging::get("recorder");
  const fs::path path = file.empty() ? (common.out.empty() ? fs::path(".") : common.out) / "run.mcap" : fs::path(file);
  if (!path.parent_path().empty()) fs::create_directories(path.parent_path());

  RecordingOptions options;
  options.writer.compression = *mcap::parse_compression(compression == "none" ? "" : compression);
  options.writer.chunk_size_bytes = static_cast<std::size_t>(chunk_kb) << 10;
  // No Header profile: MCAP's well-known ones (ros1, ros2) do not describe plain DDS with OMG IDL.
  options.flush_period = std::chrono::milliseconds(flush_ms);
  auto recording = Recording::create(path, options);
  if (!recording) throw ConfigError(recording.error().message);
  const std::string seed = common.seed ? std::to_string(*common.seed) : "";
  describe_run(*recording, {common.run_id, "", "", seed, method, "", VANTAGE_VERSION, host_name(), common.deterministic},
               common.scene);

  dds::install_signal_handlers();
  NodeSettings settings;
  settings.topics = topics;
  settings.run_id = common.run_id;
  settings.queue.max_bytes = static_cast<std::size_t>(queue_mb) << 20;
  RecorderNode service(vantage::node::participant_options(common, "recorder"), *recording, settings);
  log->info("recording {} topics on domain {} to {} ({}, flushed every {} ms)", service.counts().size(), service.domain_id(),
            path.string(), compression, flush_ms);
  if (!ready_file.empty()) std::ofstream(ready_file) << path.string() << '\n';
  log->info("ready");
  service.run();
  const bool closed = finish(*recording, service, path);
  return service.failed() || !closed ? vantage::node::kExitError : vantage::node::kExitOk;
}

}  // namespace vantage::recorder::node
