#include "vantage/sensor_sim/scan_io.hpp"

#include <bit>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

namespace vantage::sensor_sim {
namespace {

std::filesystem::path with_suffix(const std::filesystem::path& prefix, const char* suffix) {
  return prefix.string() + suffix;
}

}  // namespace

Expected<void> write_scan(const std::filesystem::path& prefix, const sensor_model::RangeImage& image) {
  if (auto ok = image.validate(); !ok) return ok;
  static_assert(std::endian::native == std::endian::little, "scan files are little endian");
  if (prefix.has_parent_path()) {
    std::error_code ec;
    std::filesystem::create_directories(prefix.parent_path(), ec);
  }
  const auto& s = image.spec;
  nlohmann::json j;
  j["sequence"] = image.sequence;
  j["stamp_s"] = image.stamp_s;
  j["spec"] = {{"width", s.width}, {"height", s.height}, {"fov_rad", s.fov_rad}, {"min_range_m", s.min_range_m},
               {"max_range_m", s.max_range_m}, {"breakdown_angle_rad", s.breakdown_angle_rad},
               {"noise_near_m", s.noise_near_m}, {"noise_near_limit_m", s.noise_near_limit_m},
               {"noise_far_fraction", s.noise_far_fraction}};
  std::vector<double> T;
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) T.push_back(image.T_world_sensor.matrix()(r, c));
  }
  j["T_world_sensor"] = T;
  j["joints_rad"] = std::vector<double>(image.joints_rad.begin(), image.joints_rad.end());
  j["angular_model"] = "kEquidistantCone";
  {
    std::ofstream f(with_suffix(prefix, ".json"));
    f << j.dump(2) << '\n';
    if (!f) return fail(ErrorCode::kIoError, "cannot write " + with_suffix(prefix, ".json").string());
  }
  {
    std::ofstream f(with_suffix(prefix, ".ranges.f32"), std::ios::binary);
    f.write(reinterpret_cast<const char*>(image.ranges_m.data()),
            static_cast<std::streamsize>(image.ranges_m.size() * sizeof(float)));
    if (!f) return fail(ErrorCode::kIoError, "cannot write " + with_suffix(prefix, ".ranges.f32").string());
  }
  const sensor_model::RayTable rays(s);
  const auto points = sensor_model::to_points(image, rays);
  std::ofstream f(with_suffix(prefix, ".ply"), std::ios::binary);
  f << "ply\nformat binary_little_endian 1.0\ncomment vantage range image " << image.sequence << "\nelement vertex "
    << points.size() << "\nproperty float x\nproperty float y\nproperty float z\nproperty int pixel\nend_header\n";
  for (const auto& p : points) {
    f.write(reinterpret_cast<const char*>(p.point.data()), 3 * sizeof(float));
    const std::int32_t px = p.pixel;
    f.write(reinterpret_cast<const char*>(&px), sizeof(px));
  }
  if (!f) return fail(ErrorCode::kIoError, "cannot write " + with_suffix(prefix, ".ply").string());
  return {};
}

Expected<sensor_model::RangeImage> read_scan(const std::filesystem::path& prefix) {
  const auto json_path = with_suffix(prefix, ".json");
  std::ifstream jf(json_path);
  if (!jf) return fail(ErrorCode::kNotFound, "cannot open " + json_path.string());
  sensor_model::RangeImage image;
  try {
    const nlohmann::json j = nlohmann::json::parse(jf);
    image.sequence = j.at("sequence").get<std::uint64_t>();
    image.stamp_s = j.at("stamp_s").get<double>();
    const auto& s = j.at("spec");
    image.spec.width = s.at("width").get<int>();
    image.spec.height = s.at("height").get<int>();
    image.spec.fov_rad = s.at("fov_rad").get<double>();
    image.spec.min_range_m = s.at("min_range_m").get<double>();
    image.spec.max_range_m = s.at("max_range_m").get<double>();
    image.spec.breakdown_angle_rad = s.at("breakdown_angle_rad").get<double>();
    image.spec.noise_near_m = s.at("noise_near_m").get<double>();
    image.spec.noise_near_limit_m = s.at("noise_near_limit_m").get<double>();
    image.spec.noise_far_fraction = s.at("noise_far_fraction").get<double>();
    const auto T = j.at("T_world_sensor").get<std::vector<double>>();
    if (T.size() != 16) return fail(ErrorCode::kIoError, json_path.string() + ": T_world_sensor needs 16 values");
    for (int r = 0; r < 4; ++r) {
      for (int c = 0; c < 4; ++c) image.T_world_sensor.matrix()(r, c) = T[static_cast<std::size_t>(4 * r + c)];
    }
    const auto q = j.at("joints_rad").get<std::array<double, kNumJoints>>();
    image.joints_rad = Eigen::Map<const Joints>(q.data());
  } catch (const nlohmann::json::exception& e) {
    return fail(ErrorCode::kIoError, json_path.string() + ": " + e.what());
  }
  if (auto ok = image.spec.validate(); !ok) return fail(ErrorCode::kIoError, json_path.string() + ": " + ok.error().message);
  const auto raw = with_suffix(prefix, ".ranges.f32");
  std::ifstream rf(raw, std::ios::binary);
  if (!rf) return fail(ErrorCode::kNotFound, "cannot open " + raw.string());
  image.ranges_m.resize(static_cast<std::size_t>(image.spec.pixel_count()));
  rf.read(reinterpret_cast<char*>(image.ranges_m.data()), static_cast<std::streamsize>(image.ranges_m.size() * sizeof(float)));
  if (rf.gcount() != static_cast<std::streamsize>(image.ranges_m.size() * sizeof(float)) || rf.peek() != EOF) {
    return fail(ErrorCode::kIoError, raw.string() + ": expected exactly width*height float32 values");
  }
  if (auto ok = image.validate(); !ok) return fail(ErrorCode::kIoError, prefix.string() + ": " + ok.error().message);
  return image;
}

}  // namespace vantage::sensor_sim
