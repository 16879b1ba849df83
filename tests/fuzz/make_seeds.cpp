// Writes the fuzz targets' seed corpora (tests/fuzz/corpus/) from real data: the messages of a
// recorded run (run.mcap) and its map, the shipped meshes, the SCIP emulator's replies. Large
// samples are cut down to real parts (a 16 x 12 window of a range image, 64 model points, a
// 64^3 window of the map) so the committed corpus stays small and the fuzzer fast.
//
//   vantage_fuzz_seeds RUN_FOLDER OUT_FOLDER     (RUN_FOLDER holds run.mcap and map.bt)
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <string>
#include <vector>

#include "vantage/core/process.hpp"
#include "vantage/dds/raw.hpp"
#include "vantage/map/map_delta.hpp"
#include "vantage/map/octomap_io.hpp"
#include "vantage/mcap/reader.hpp"
#include "vantage/mcap/writer.hpp"
#include "vantage/scene/cloud_io.hpp"
#include "vantage/scip/emulator.hpp"
#include "vantage/scip/protocol.hpp"

namespace fs = std::filesystem;
namespace msg = vantage::msg;

namespace {

[[noreturn]] void die(const std::string& what) {
  std::fprintf(stderr, "vantage_fuzz_seeds: %s\n", what.c_str());
  std::exit(1);
}

void write_file(const fs::path& file, const void* data, std::size_t size) {
  fs::create_directories(file.parent_path());
  std::ofstream out(file, std::ios::binary | std::ios::trunc);
  out.write(static_cast<const char*>(data), static_cast<std::streamsize>(size));
  if (!out) die("cannot write " + file.string());
}

void write_file(const fs::path& file, const std::vector<std::uint8_t>& bytes) { write_file(file, bytes.data(), bytes.size()); }
void write_file(const fs::path& file, const std::string& text) { write_file(file, text.data(), text.size()); }

std::vector<std::uint8_t> read_file(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) die("cannot read " + file.string());
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// The fuzz_cdr selector of each type (fuzz_cdr.cpp's switch).
const std::map<std::string, int> kSelector = {
    {"vantage::msg::JointState", 0},      {"vantage::msg::JointTrajectory", 1}, {"vantage::msg::MotionResult", 2},
    {"vantage::msg::ScanRequest", 3},     {"vantage::msg::RangeImage", 4},      {"vantage::msg::MapDelta", 5},
    {"vantage::msg::MapSnapshot", 6},     {"vantage::msg::RegisteredScan", 7},  {"vantage::msg::ModelUpdate", 8},
    {"vantage::msg::ViewPlanRequest", 9}, {"vantage::msg::ViewCandidates", 10}, {"vantage::msg::PlanRequest", 11},
    {"vantage::msg::PlanResult", 12},     {"vantage::msg::ServiceStatus", 13}};

template <typename T>
T decode(const std::vector<std::uint8_t>& cdr) {
  auto m = vantage::dds::from_cdr<T>(cdr);
  if (!m) die(m.error().message);
  return *m;
}

// A recorded message cut down to a small real part, re-encoded.
std::vector<std::uint8_t> shrink(const std::string& type, const std::vector<std::uint8_t>& cdr) {
  if (type == "vantage::msg::RangeImage") {
    auto m = decode<msg::RangeImage>(cdr);
    const std::uint32_t w = 16, h = 12, u0 = m.width() / 2 - w / 2, v0 = m.height() / 2 - h / 2;
    std::vector<float> window;
    for (std::uint32_t v = v0; v < v0 + h; ++v) {
      for (std::uint32_t u = u0; u < u0 + w; ++u) window.push_back(m.ranges_m()[v * m.width() + u]);
    }
    m.width(w);
    m.height(h);
    m.ranges_m(window);
    return vantage::dds::to_cdr(m);
  }
  if (type == "vantage::msg::ModelUpdate") {
    auto m = decode<msg::ModelUpdate>(cdr);
    if (m.points().size() > 64) m.points().resize(64);
    return vantage::dds::to_cdr(m);
  }
  return cdr;
}

void cdr_and_map_seeds(const fs::path& run, const fs::path& out) {
  auto reader = vantage::mcap::Reader::open(run / "run.mcap");
  if (!reader) die(reader.error().message);
  // Per type, the smallest few samples and one from the middle of the run.
  std::map<std::string, std::vector<std::vector<std::uint8_t>>> by_type;
  std::map<std::uint16_t, std::vector<std::uint8_t>> first_on_channel;
  auto read = reader->read_messages([&](const vantage::mcap::MessageView& m) {
    const auto& channel = reader->channels().at(m.channel_id);
    const auto& schema = reader->schemas().at(channel.schema_id);
    const auto* p = reinterpret_cast<const std::uint8_t*>(m.data.data());
    by_type[schema.name].emplace_back(p, p + m.data.size());
    if (!first_on_channel.contains(m.channel_id)) first_on_channel[m.channel_id].assign(p, p + m.data.size());
    return true;
  });
  if (!read) die(read.error().message);
  for (auto& [type, samples] : by_type) {
    const auto middle = samples[samples.size() / 2];
    std::stable_sort(samples.begin(), samples.end(), [](const auto& a, const auto& b) { return a.size() < b.size(); });
    samples.resize(std::min<std::size_t>(samples.size(), 3));
    samples.push_back(middle);
    // Only the project's own types have a fuzz target: the Foxglove channels vantage_report adds
    // to a recording are not vantage CDR.
    const auto selected = kSelector.find(type);
    if (selected == kSelector.end()) {
      std::printf("%s: no fuzz_cdr target, skipped\n", type.c_str());
      continue;
    }
    const int selector = selected->second;
    int n = 0;
    for (const auto& cdr : samples) {
      auto small = shrink(type, cdr);
      if (type == "vantage::msg::MapDelta" || type == "vantage::msg::MapSnapshot") {
        // The payload is the map decoders' input; the CDR seed keeps a short one.
        // Their maps are the run's 256^3 grid: decoding one takes seconds under the sanitizers, so
        // the map seeds are cut to a small grid: the delta's changes in a 32^3 box round the
        // bunny (voxels 154..185, 112..143, 8..39), indexed as in fuzz_map_delta's 32^3 map, with
        // and without zstd; the snapshots are the map windows below.
        if (type == "vantage::msg::MapDelta") {
          auto m = decode<msg::MapDelta>(cdr);
          auto delta = vantage::map::decode(m.payload());
          if (!delta) die(delta.error().message);
          std::vector<std::pair<std::uint32_t, vantage::map::Occupancy>> boxed;
          for (const auto& [index, state] : delta->changes) {
            const int x = static_cast<int>(index % 256) - 154, y = static_cast<int>(index / 256 % 256) - 112,
                      z = static_cast<int>(index / 65536) - 8;
            if (x >= 0 && x < 32 && y >= 0 && y < 32 && z >= 0 && z < 32) {
              boxed.emplace_back(static_cast<std::uint32_t>(x + 32 * (y + 32 * z)), state);
            }
          }
          delta->changes = std::move(boxed);  // still ascending: x fastest in both grids
          for (const bool zstd : {true, false}) {
            write_file(out / "map_delta" / ("delta_" + std::to_string(n) + (zstd ? "_zstd" : "")),
                       vantage::map::encode(*delta, vantage::map::EncodeOptions{zstd, 1}));
          }
        }
        if (small.size() > 32768) continue;
      }
      small.insert(small.begin(), static_cast<std::uint8_t>(selector));
      const auto name = type.substr(type.rfind(':') + 1);
      write_file(out / "cdr" / (name + "_" + std::to_string(n++)), small);
    }
  }

  // An MCAP of the run's schemas and channels with one (cut down) message each, its metadata and
  // the scene: zstd, lz4 and uncompressed chunks, and the zstd file cut short (no footer).
  for (auto compression : {vantage::mcap::Compression::kZstd, vantage::mcap::Compression::kLz4,
                           vantage::mcap::Compression::kNone}) {
    const auto name = std::string(vantage::mcap::compression_name(compression));
    const auto file = out / "mcap" / ("run_" + (name.empty() ? std::string("none") : name) + ".mcap");
    fs::create_directories(file.parent_path());
    vantage::mcap::WriterOptions options;
    options.compression = compression;
    options.chunk_size_bytes = 4096;
    auto writer = vantage::mcap::Writer::open(file, options);
    if (!writer) die(writer.error().message);
    std::map<std::uint16_t, std::uint16_t> schema_ids;
    std::uint32_t sequence = 0;
    for (const auto& [channel_id, cdr] : first_on_channel) {
      const auto& channel = reader->channels().at(channel_id);
      const auto& schema = reader->schemas().at(channel.schema_id);
      if (!schema_ids.contains(schema.id)) {
        // The schema text is the IDL; a short one keeps the seed small (the reader does not parse it).
        const std::string text = "module vantage { module msg { struct " + schema.name.substr(schema.name.rfind(':') + 1) + "; }; };";
        schema_ids[schema.id] = writer->add_schema(schema.name, schema.encoding, std::as_bytes(std::span(text)));
      }
      const auto id = writer->add_channel(schema_ids[schema.id], channel.topic, channel.message_encoding, channel.metadata);
      const auto small = shrink(schema.name, cdr);
      if (small.size() > 4096) continue;
      const std::uint64_t log_time_ns = 1000u * ++sequence;
      if (auto ok = writer->write(id, sequence, log_time_ns, log_time_ns, std::as_bytes(std::span(small))); !ok) {
        die(ok.error().message);
      }
    }
    const auto metadata = reader->read_all_metadata();
    if (!metadata) die(metadata.error().message);
    for (const auto& m : *metadata) (void)writer->write_metadata(m.name, m.metadata);
    for (const auto& index : reader->attachment_indexes()) {
      if (index.name.starts_with("scene/")) {
        auto a = reader->read_attachment(index).value();
        (void)writer->write_attachment(a.name, a.media_type, a.log_time_ns, a.create_time_ns, a.data);
      }
    }
    if (auto ok = writer->close(); !ok) die(ok.error().message);
    if (compression == vantage::mcap::Compression::kZstd) {
      auto bytes = read_file(file);
      bytes.resize(bytes.size() * 2 / 3);
      write_file(out / "mcap" / "run_zstd_cut.mcap", bytes);
    }
  }

  // The run's map in a 64^3 window round the object (fuzz_octomap.cpp's grid), as .bt and .ot,
  // each behind fuzz_octomap's selector byte (0: .bt, 1: .ot).
  vantage::map::GridSpec window;
  window.origin_m = {0.10, -0.32, 0.0};
  window.dims = {64, 64, 64};
  auto map = vantage::map::read_octomap(run / "map.bt", window);
  if (!map) die(map.error().message);
  // The .ot keeps every voxel's log-odds: from a 16^3 window on the bunny's flank (~20 KB).
  vantage::map::GridSpec small_window;
  small_window.origin_m = {0.30, -0.08, 0.20};
  small_window.dims = {16, 16, 16};
  auto small_map = vantage::map::read_octomap(run / "map.bt", small_window);
  if (!small_map) die(small_map.error().message);
  for (const std::string ext : {"bt", "ot"}) {
    const auto tmp = out / ("window." + ext);
    if (auto ok = vantage::map::write_octomap(ext == "bt" ? *map : *small_map, tmp); !ok) die(ok.error().message);
    auto bytes = read_file(tmp);
    fs::remove(tmp);
    bytes.insert(bytes.begin(), ext == "bt" ? 0 : 1);
    write_file(out / "octomap" / ("map_window_" + ext), bytes);
  }
  // The windows as snapshots.
  write_file(out / "map_snapshot" / "map_window_64", map->occupancy().encode_snapshot());
  write_file(out / "map_snapshot" / "map_window_16", small_map->occupancy().encode_snapshot());
}

// The shipped scenes, and the shipped robot as it is and with its meshes as boxes (fuzz_urdf
// reads no mesh file, so only the second gets past the links to the chain's checks).
void text_seeds(const fs::path& source, const fs::path& out) {
  fs::create_directories(out / "scene");
  for (const std::string name : {"bunny", "chair", "teapot"}) {
    fs::copy_file(source / "config/scenes" / (name + ".yaml"), out / "scene" / (name + ".yaml"),
                  fs::copy_options::overwrite_existing);
  }
  const auto urdf = read_file(source / "config/robots/kuka_kr5_sixx_r650/kr5_sixx_r650.urdf");
  const std::string text(urdf.begin(), urdf.end());
  write_file(out / "urdf" / "kr5_sixx_r650.urdf", text);
  write_file(out / "urdf" / "kr5_sixx_r650_boxes.urdf",
             std::regex_replace(text, std::regex("<mesh[^>]*/>"), "<box size=\"0.1 0.1 0.1\"/>"));
}

void cloud_seeds(const fs::path& source, const fs::path& out) {
  const auto mesh = source / "config/scenes/meshes/teapot.ply";
  fs::create_directories(out / "ply");
  fs::copy_file(mesh, out / "ply" / "teapot.ply", fs::copy_options::overwrite_existing);
  auto points = vantage::scene::read_ply(source / "config/scenes/meshes/bunny.ply");
  if (!points) die(points.error().message);
  points->resize(200);
  fs::create_directories(out / "pcd");
  if (!vantage::scene::write_ply(out / "ply" / "bunny_200_binary.ply", *points, true)) die("write_ply");
  if (!vantage::scene::write_ply(out / "ply" / "bunny_200_ascii.ply", *points, false)) die("write_ply");
  if (!vantage::scene::write_pcd(out / "pcd" / "bunny_200_binary.pcd", *points, true)) die("write_pcd");
  if (!vantage::scene::write_pcd(out / "pcd" / "bunny_200_ascii.pcd", *points, false)) die("write_pcd");
}

// A scanner that sees a wall at 1 m with a gap: replies with returns, no-returns and errors.
class WallSource : public vantage::scip::LineSource {
 public:
  void measure(double, std::span<const double> angles_rad, std::span<float> ranges_m) override {
    for (std::size_t i = 0; i < angles_rad.size(); ++i) {
      ranges_m[i] = i % 50 < 3 ? std::numeric_limits<float>::quiet_NaN()
                               : static_cast<float>(1.0 / std::max(0.2, std::cos(angles_rad[i])));
    }
  }
};

void scip_seeds(const fs::path& out) {
  const std::vector<std::string> session = {"SCIP2.0\n", "VV\n", "PP\n", "II\n", "BM\n", "GD0044072501\n",
                                            "MD0044072501001;tag\n", "MS0300040002100\n", "QT\n"};
  int n = 0;
  for (const auto& model : {vantage::scip::urg_04lx(), vantage::scip::ust_10lx()}) {
    for (int faulty = 0; faulty < 2; ++faulty) {
      WallSource source;
      vantage::scip::Faults faults;
      if (faulty) faults.bad_sum_every = 2, faults.garbage_every = 3;
      vantage::scip::Device device(model, source, faults, 7);
      std::string host, replies;
      double t = 0.0;
      for (const auto& command : session) {
        host += command;
        replies += device.on_input(command, t);
        for (int i = 0; i < 3; ++i) replies += device.poll(t += 0.1);
      }
      // fuzz_scip's first byte: the size of the pieces the stream is fed in.
      write_file(out / "scip" / ("replies_" + std::to_string(n)), std::string(1, static_cast<char>(n * 7)) + replies);
      if (n == 0) write_file(out / "scip" / "host_commands", std::string(1, '\x0f') + host);
      ++n;
    }
  }
}

}  // namespace

// The one catch ladder (docs/contracts.md, "Exit codes"): nothing this process throws ends in std::terminate.
int main(int argc, char** argv) {
  return vantage::run_main("fuzz_seeds", [&] {
    if (argc != 3) die("usage: vantage_fuzz_seeds RUN_FOLDER OUT_FOLDER");
    const fs::path run = argv[1], out = argv[2];
    cdr_and_map_seeds(run, out);
    cloud_seeds(VANTAGE_FUZZ_SOURCE_DIR, out);
    text_seeds(VANTAGE_FUZZ_SOURCE_DIR, out);
    scip_seeds(out);
    std::printf("seeds written to %s\n", out.c_str());
    return 0;
  });
}
