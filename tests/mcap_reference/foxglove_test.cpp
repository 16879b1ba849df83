// Foxglove's 3D channels (vantage::tools::foxglove, `vantage_mcap foxglove`): a raw recording of
// joint states, range images, registered scans (one again later, one before its image), model updates, map deltas and snapshots (one gap
// repaired by a snapshot, one stale snapshot) and view candidates is converted; Foxglove's own
// decoders (@foxglove/omgidl-parser, @foxglove/omgidl-serialization, foxglove_check.mjs) read the
// foxglove/ channels and compare them with values computed here independently: every link transform
// with the arm's forward kinematics to 1e-9, each cloud's point count and pose, the model's points,
// the cubes shown after every map message with the map's occupied voxels, the arrows with the
// candidates. check.mjs then reads the whole file (every CRC, every message of every channel).
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "support/run_command.hpp"
#include "vantage/dds/convert.hpp"
#include "vantage/dds/topics.hpp"
#include "vantage/idl/schemas.hpp"
#include "vantage/kinematics/arm_model.hpp"
#include "vantage/map/map_delta.hpp"
#include "vantage/map/occupancy_map.hpp"
#include "vantage/mcap/mcap.hpp"
#include "vantage/robot/robot.hpp"
#include "vantage/scene/scene.hpp"
#include "vantage/sensor_model/range_image.hpp"
#include "vantage/tools/cdr.hpp"
#include "vantage/tools/foxglove.hpp"
#include "vantage/tools/foxglove_cdr.hpp"

namespace vantage {
namespace {

namespace fs = std::filesystem;
namespace fox = tools::foxglove;
using json = nlohmann::ordered_json;
using vantage::test::run_command;

json arr3(const Eigen::Vector3d& v) { return json::array({v.x(), v.y(), v.z()}); }
json arr4(const Eigen::Quaterniond& q) { return json::array({q.x(), q.y(), q.z(), q.w()}); }

msg::Header header(std::uint64_t seq, std::uint64_t stamp_ns) {
  msg::Header h;
  h.run_id("fox-test");
  h.scan_sequence(seq);
  h.stamp_ns(stamp_ns);
  h.frame_id("world");
  return h;
}

/// A raw recording as the recorder writes it: schemas from schema_idl, one channel per topic.
class RawRecording {
 public:
  explicit RawRecording(const fs::path& file) : writer_(std::move(*mcap::Writer::open(file, {}))) {}
  template <typename T>
  void add(const dds::Topic<T>& topic, const T& message, std::uint64_t log_time_ns) {
    const std::string name(topic.name);
    if (!channels_.contains(name)) {
      const std::string type = std::string("vantage::msg::") + dds::TypeSupportOf<T>::kName;
      const std::string idl = idl::schema_idl(type);
      const auto schema = writer_.add_schema(type, idl::kSchemaEncoding, std::as_bytes(std::span(idl.data(), idl.size())));
      channels_[name] = writer_.add_channel(schema, name, "cdr");
    }
    ASSERT_TRUE(writer_.write(channels_[name], ++sequence_, log_time_ns, log_time_ns, tools::to_cdr(message)));
  }
  mcap::Writer& writer() { return writer_; }

 private:
  mcap::Writer writer_;
  std::map<std::string, std::uint16_t> channels_;
  std::uint32_t sequence_ = 0;
};

TEST(FoxgloveChannels, DecodeWithFoxglovesReadersToWhatTheRawTopicsGive) {
  const fs::path dir = fs::path(VANTAGE_TEST_OUTPUT_DIR) / "foxglove";
  fs::create_directories(dir);
  const fs::path raw_file = dir / "raw.mcap", fox_file = dir / "foxglove.mcap", sidecar = dir / "foxglove.expected.json";
  const fs::path scene_file = VANTAGE_SCENE_FILE;
  const scene::SceneSetup setup = scene::load_scene_setup(scene_file);
  const kinematics::ArmModel arm = robot::make_arm(setup.robot, setup.file);
  const kinematics::Joints q0 = robot::initial_joints(setup.robot);

  json expected = {{"tolerance", 1e-9}, {"transforms", json::array()}, {"robot", json::array()}, {"scans", json::array()},
                   {"model", json::array()}, {"map", json::array()}, {"map_final", json::array()},
                   {"candidates", json::array()}};
  std::uint64_t t = 1'766'571'300'000'000'000ULL;
  {
    RawRecording rec(raw_file);
    ASSERT_TRUE(rec.writer().write_metadata("run", {{"run_id", "fox-test"}, {"scene_file", scene_file.string()}}));

    // Joint states: five configurations about the start.
    for (int k = 0; k < 5; ++k) {
      kinematics::Joints q = q0;
      for (int j = 0; j < 6; ++j) q[j] += 0.05 * (k + 1) * ((j % 2) ? -1.0 : 1.0);
      msg::JointState js;
      js.header(header(0, t + 7));
      for (int j = 0; j < 6; ++j) js.positions_rad()[static_cast<std::size_t>(j)] = q[j];
      rec.add(dds::topics::kJointState, js, t += 10'000'000);
      std::vector<geometry::Pose> T_world_link;
      arm.link_poses(q, T_world_link);
      json frames = json::array();
      for (std::size_t i = 0; i < T_world_link.size(); ++i) {
        frames.push_back({{"parent", "world"}, {"child", arm.frame_names()[i]},
                          {"translation", arr3(T_world_link[i].translation())},
                          {"rotation", arr4(Eigen::Quaterniond(T_world_link[i].rotation()))}});
      }
      expected["transforms"].push_back(frames);
    }
    for (int i = 0; i < kinematics::ArmModel::kNumFrames; ++i) {
      const auto& mesh = arm.shape(i).mesh;
      if (!mesh.empty()) expected["robot"].push_back({{"frame_id", arm.frame_names()[static_cast<std::size_t>(i)]},
                                                      {"triangles", mesh.triangles.size()}});
    }

    // Range images and their registrations (corrected poses): scans 1 and 2 in order, scan 1
    // registered again later (a held-back scan fused at a new pose), scan 3's registration
    // recorded before its image; and a registration of a scan that was never recorded (no cloud).
    sensor_model::SensorSpec spec;
    spec.width = 64;
    spec.height = 48;
    const geometry::Pose T_measured = arm.forward(q0);
    std::map<std::uint64_t, msg::RangeImage> images;
    std::map<std::uint64_t, std::pair<std::size_t, Eigen::Vector3d>> returns;  // finite count, first point
    for (std::uint64_t seq = 1; seq <= 3; ++seq) {
      sensor_model::RangeImage image;
      image.sequence = seq;
      image.spec = spec;
      image.T_world_sensor = T_measured;
      image.ranges_m.resize(static_cast<std::size_t>(spec.pixel_count()));
      std::size_t finite = 0;
      std::optional<Eigen::Vector3d> first;
      for (int v = 0; v < spec.height; ++v) {
        for (int u = 0; u < spec.width; ++u) {
          const int i = v * spec.width + u;
          float r = 0.4f + 0.001f * static_cast<float>((u * 7 + v * 3 + static_cast<int>(seq)) % 200);
          if ((u + v + static_cast<int>(seq)) % 11 == 0) r = std::numeric_limits<float>::quiet_NaN();
          if ((u * v) % 13 == 5) r = std::numeric_limits<float>::infinity();
          if (i % 97 == 3) r = -std::numeric_limits<float>::infinity();
          if (!sensor_model::in_cone(spec, u, v)) r = std::numeric_limits<float>::quiet_NaN();
          image.ranges_m[static_cast<std::size_t>(i)] = r;
          if (std::isfinite(r)) {
            ++finite;
            if (!first) first = sensor_model::ray_direction(spec, u, v) * static_cast<double>(r);
          }
        }
      }
      auto m = dds::to_msg(image, "fox-test");
      ASSERT_TRUE(m) << m.error().message;
      images[seq] = *m;
      returns[seq] = {finite, *first};
    }
    auto registration = [&](std::uint64_t seq, double shift) {
      geometry::Pose T = T_measured;
      T.translation() += Eigen::Vector3d(shift, -0.001, 0.0005);
      T.linear() = T.linear() * Eigen::AngleAxisd(10.0 * shift, Eigen::Vector3d::UnitZ()).toRotationMatrix();
      msg::RegisteredScan scan;
      scan.header(header(seq, t + 3));
      scan.status(msg::kRegistrationOk);
      scan.T_world_sensor(dds::to_msg(T));
      expected["scans"].push_back({{"points", returns[seq].first}, {"position", arr3(T.translation())},
                                   {"orientation", arr4(Eigen::Quaterniond(T.rotation()))},
                                   {"first", arr3(returns[seq].second)}});
      return scan;
    };
    for (std::uint64_t seq = 1; seq <= 2; ++seq) {
      rec.add(dds::topics::kRangeImage, images[seq], t += 10'000'000);
      rec.add(dds::topics::kRegisteredScan, registration(seq, 0.002 * static_cast<double>(seq)), t += 10'000'000);
    }
    rec.add(dds::topics::kRegisteredScan, registration(1, 0.004), t += 10'000'000);
    rec.add(dds::topics::kRegisteredScan, registration(3, 0.006), t += 10'000'000);
    rec.add(dds::topics::kRangeImage, images[3], t += 10'000'000);
    msg::RegisteredScan orphan;
    orphan.header(header(9, t));
    orphan.T_world_sensor(dds::to_msg(T_measured));
    rec.add(dds::topics::kRegisteredScan, orphan, t += 10'000'000);

    // Model updates: 300 points, then 50 of them moved and 50 new.
    std::map<std::uint32_t, Eigen::Vector3f> model;
    for (int u = 0; u < 2; ++u) {
      msg::ModelUpdate update;
      update.header(header(1, t));
      const std::uint32_t from = u == 0 ? 0 : 250, to = u == 0 ? 300 : 350;
      for (std::uint32_t id = from; id < to; ++id) {
        msg::ModelPoint p;
        p.id(id);
        const Eigen::Vector3f v(0.5f + 0.001f * static_cast<float>(id), 0.01f * static_cast<float>(id % 17),
                                0.3f + 0.002f * static_cast<float>(u));
        p.position_m({v.x(), v.y(), v.z()});
        update.points().push_back(p);
        model[id] = v;
      }
      rec.add(dds::topics::kModelUpdate, update, t += 10'000'000);
      std::vector<std::array<double, 3>> sorted;
      for (const auto& [id, v] : model) sorted.push_back({v.x(), v.y(), v.z()});
      std::sort(sorted.begin(), sorted.end());
      expected["model"].push_back({{"points", model.size()}, {"sorted", sorted}});
    }

    // The map on a 40 x 36 x 30 grid: deltas 0->1, 1->2, a stale snapshot (v2), the delta 3->4
    // before the snapshot at v3 that fills the gap (2->3 was never recorded).
    map::GridSpec grid;
    grid.origin_m = {0.1, -0.2, 0.0};
    grid.voxel_m = 0.01;
    grid.dims = {40, 36, 30};
    map::OccupancyMap truth(grid);
    auto change = [&](std::uint64_t base, auto&& pick) {
      map::MapDelta d;
      d.base_version = base;
      d.new_version = base + 1;
      for (std::uint32_t i = 0; i < grid.voxel_count(); ++i) {
        if (auto s = pick(grid.key(i), truth.at_index(i)); s && *s != truth.at_index(i)) d.changes.emplace_back(i, *s);
      }
      return d;
    };
    auto publish_delta = [&](const map::MapDelta& d, bool record) {
      msg::MapDelta m;
      m.header(header(d.new_version, t));
      m.base_version(d.base_version);
      m.new_version(d.new_version);
      m.grid().origin_m(dds::to_msg(grid.origin_m));
      m.grid().voxel_m(grid.voxel_m);
      m.grid().dims({static_cast<std::uint32_t>(grid.dims.x()), static_cast<std::uint32_t>(grid.dims.y()),
                     static_cast<std::uint32_t>(grid.dims.z())});
      m.change_count(static_cast<std::uint32_t>(d.changes.size()));
      m.payload(map::encode(d));
      ASSERT_TRUE(truth.apply(d));
      if (record) rec.add(dds::topics::kMapDelta, m, t += 10'000'000);
    };
    auto publish_snapshot = [&](const map::OccupancyMap& map) {
      msg::MapSnapshot s;
      s.header(header(map.version(), t));
      s.version(map.version());
      s.grid().origin_m(dds::to_msg(grid.origin_m));
      s.grid().voxel_m(grid.voxel_m);
      s.grid().dims({static_cast<std::uint32_t>(grid.dims.x()), static_cast<std::uint32_t>(grid.dims.y()),
                     static_cast<std::uint32_t>(grid.dims.z())});
      s.payload(map.encode_snapshot());
      rec.add(dds::topics::kMapSnapshot, s, t += 10'000'000);
    };
    auto expect_map = [&] {
      expected["map"].push_back({{"log_time_ns", std::to_string(t)}, {"occupied", truth.count(map::Occupancy::kOccupied)}});
    };
    using O = map::Occupancy;
    // A floor slab and a box, free space above the floor.
    publish_delta(change(0, [](const Eigen::Vector3i& k, O) -> std::optional<O> {
                    if (k.z() == 0) return O::kOccupied;
                    if (k.x() >= 10 && k.x() < 18 && k.y() >= 5 && k.y() < 20 && k.z() < 9) return O::kOccupied;
                    if (k.z() < 20) return O::kFree;
                    return std::nullopt;
                  }),
                  true);
    expect_map();
    // The box's top half is found free (bricks left partly or wholly empty) and a post appears.
    publish_delta(change(1, [](const Eigen::Vector3i& k, O) -> std::optional<O> {
                    if (k.x() >= 10 && k.x() < 18 && k.y() >= 5 && k.y() < 20 && k.z() >= 4 && k.z() < 9) return O::kFree;
                    if (k.x() >= 30 && k.x() < 33 && k.y() >= 30 && k.y() < 33 && k.z() < 25) return O::kOccupied;
                    return std::nullopt;
                  }),
                  true);
    expect_map();
    publish_snapshot(truth);  // v2: stale for the converter, nothing to show
    // 2->3 is lost (a gap), 3->4 held until the snapshot at v3.
    publish_delta(change(2, [](const Eigen::Vector3i& k, O) -> std::optional<O> {
                    if (k.z() == 0 && k.x() < 8) return O::kFree;  // a hole in the slab, whole bricks emptied
                    return std::nullopt;
                  }),
                  false);
    const map::OccupancyMap at_v3 = truth;
    publish_delta(change(3, [](const Eigen::Vector3i& k, O) -> std::optional<O> {
                    if (k.x() >= 20 && k.x() < 22 && k.y() >= 0 && k.y() < 36 && k.z() >= 1 && k.z() < 3) return O::kOccupied;
                    return std::nullopt;
                  }),
                  true);
    publish_snapshot(at_v3);
    expect_map();  // the snapshot and the held delta, at the snapshot's log time
    for (std::uint32_t i = 0; i < grid.voxel_count(); ++i) {
      if (truth.at_index(i) == O::kOccupied) expected["map_final"].push_back(arr3(grid.center(grid.key(i))));
    }
    std::vector<std::array<double, 3>> final_sorted = expected["map_final"].get<std::vector<std::array<double, 3>>>();
    std::sort(final_sorted.begin(), final_sorted.end());
    expected["map_final"] = final_sorted;

    // View candidates: three, best first.
    msg::ViewCandidates candidates;
    candidates.header(header(2, t));
    json positions = json::array(), axes = json::array();
    for (int i = 0; i < 3; ++i) {
      msg::ViewCandidate c;
      const Eigen::Vector3d p(0.4 + 0.1 * i, -0.2 * i, 0.5);
      const Eigen::Vector3d axis = Eigen::Vector3d(0.2 - 0.3 * i, 0.5, -1.0).normalized();
      geometry::Pose T = geometry::Pose::Identity();
      T.translation() = p;
      T.linear() = Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), axis).toRotationMatrix();
      c.T_world_sensor(dds::to_msg(T));
      c.viewing_axis(dds::to_msg(axis));
      c.score(10.0 - i);
      candidates.candidates().push_back(c);
      positions.push_back(arr3(p));
      axes.push_back(arr3(axis));
    }
    rec.add(dds::topics::kViewCandidates, candidates, t += 10'000'000);
    expected["candidates"].push_back({{"positions", positions}, {"axes", axes}});
    ASSERT_TRUE(rec.writer().close());
  }
  std::ofstream(sidecar) << expected.dump() << '\n';

  fs::remove(fox_file);
  auto summary = fox::convert(raw_file, fox_file);
  ASSERT_TRUE(summary) << summary.error().message;
  EXPECT_EQ(summary->written.at(fox::kTransformsTopic), 5u);
  EXPECT_EQ(summary->written.at(fox::kRobotTopic), 1u);
  EXPECT_EQ(summary->written.at(fox::kScansTopic), 4u);
  EXPECT_EQ(summary->scans_without_image, 1u);
  EXPECT_EQ(summary->written.at(fox::kModelTopic), 2u);
  EXPECT_EQ(summary->model_points, 350u);
  EXPECT_EQ(summary->written.at(fox::kMapTopic), 3u);
  EXPECT_EQ(summary->occupied_voxels, expected["map_final"].size());
  EXPECT_EQ(summary->written.at(fox::kCandidatesTopic), 1u);

  // Every raw record is still there, byte for byte.
  auto raw = mcap::Reader::open(raw_file);
  auto converted = mcap::Reader::open(fox_file);
  ASSERT_TRUE(raw && converted);
  ASSERT_TRUE(mcap::verify(fox_file));
  std::vector<std::vector<std::byte>> raw_payloads, kept_payloads;
  ASSERT_TRUE(raw->read_messages([&](const mcap::MessageView& m) {
    raw_payloads.emplace_back(m.data.begin(), m.data.end());
    return true;
  }));
  ASSERT_TRUE(converted->read_messages([&](const mcap::MessageView& m) {
    if (!converted->channels().at(m.channel_id).topic.starts_with("foxglove/")) kept_payloads.emplace_back(m.data.begin(), m.data.end());
    return true;
  }));
  EXPECT_EQ(kept_payloads, raw_payloads);

  // Converting the converted file again replaces its foxglove/ channels: the same counts.
  const fs::path again = dir / "again.mcap";
  fs::remove(again);
  auto second = fox::convert(fox_file, again);
  ASSERT_TRUE(second) << second.error().message;
  EXPECT_EQ(second->replaced_channels, 6u);
  EXPECT_EQ(second->written, summary->written);

  ASSERT_TRUE(fs::exists(VANTAGE_MCAP_REFERENCE_DIR "/node_modules/@foxglove/omgidl-serialization"))
      << "the reference reader is not installed: run deploy/install_deps.sh (npm ci in " VANTAGE_MCAP_REFERENCE_DIR ")";
  {
    const auto [status, output] = run_command(fmt::format("'{}' '{}/foxglove_check.mjs' '{}' '{}' 2>&1", VANTAGE_NODE,
                                                  VANTAGE_MCAP_REFERENCE_DIR, fox_file.string(), sidecar.string()));
    ASSERT_EQ(status, 0) << output;
    const json result = json::parse(output);
    EXPECT_TRUE(result["problems"].empty()) << result["problems"].dump(2);
    EXPECT_EQ(result["checked"]["transforms"], 5 * kinematics::ArmModel::kNumFrames);
    EXPECT_EQ(result["checked"]["scan clouds"], 4);
    EXPECT_EQ(result["checked"]["model clouds"], 2);
    EXPECT_EQ(result["checked"]["map updates"], 3);
    EXPECT_EQ(result["checked"]["candidate lists"], 1);
    EXPECT_EQ(result["cubes"], expected["map_final"].size());
  }
  {
    // A check of the check: one transform moved by 1e-6 is named.
    json wrong = expected;
    wrong["transforms"][2][3]["translation"][1] = wrong["transforms"][2][3]["translation"][1].get<double>() + 1e-6;
    const fs::path bad = dir / "foxglove.bad.json";
    std::ofstream(bad) << wrong.dump() << '\n';
    const auto [status, output] = run_command(fmt::format("'{}' '{}/foxglove_check.mjs' '{}' '{}' 2>&1", VANTAGE_NODE,
                                                  VANTAGE_MCAP_REFERENCE_DIR, fox_file.string(), bad.string()));
    EXPECT_EQ(status, 1) << output;
    EXPECT_NE(output.find("transforms 2 "), std::string::npos) << output;
  }
  {
    const auto [status, output] =
        run_command(fmt::format("'{}' '{}/check.mjs' '{}' 2>&1", VANTAGE_NODE, VANTAGE_MCAP_REFERENCE_DIR, fox_file.string()));
    ASSERT_EQ(status, 0) << output;
    const json result = json::parse(output);
    EXPECT_TRUE(result["problems"].empty()) << result["problems"].dump(2);
    EXPECT_EQ(result["channels"].size(), 7u + 6u);
  }
}

// The committed idl/foxglove files are what @foxglove/schemas (the pinned version) generates.
TEST(FoxgloveChannels, TheCommittedIdlIsThePackagesSchemas) {
  ASSERT_TRUE(fs::exists(VANTAGE_MCAP_REFERENCE_DIR "/node_modules/@foxglove/schemas"))
      << "@foxglove/schemas is not installed: run deploy/install_deps.sh (npm ci in " VANTAGE_MCAP_REFERENCE_DIR ")";
  const auto [status, output] = run_command(fmt::format("'{}' '{}/foxglove_idl.mjs' --check '{}' 2>&1", VANTAGE_NODE,
                                                VANTAGE_MCAP_REFERENCE_DIR, VANTAGE_FOXGLOVE_IDL_DIR));
  EXPECT_EQ(status, 0) << output;
  EXPECT_FALSE(fox::schemas_version().empty());
  EXPECT_NE(fox::schemas_version(), "unknown");
  for (auto name : {fox::kFrameTransformsSchema, fox::kPointCloudSchema, fox::kSceneUpdateSchema}) {
    EXPECT_FALSE(fox::schema_idl(name).empty()) << name;
  }
}

}  // namespace
}  // namespace vantage
