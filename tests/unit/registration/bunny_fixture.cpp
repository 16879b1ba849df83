#include "bunny_fixture.hpp"

#include <cmath>
#include <stdexcept>
#include <unordered_map>

#include "vantage/scene/mesh_io.hpp"
#include "vantage/scene/primitives.hpp"

#ifndef VANTAGE_SOURCE_DIR
#error "VANTAGE_SOURCE_DIR must be defined"
#endif

namespace vantage::registration::testing {

BunnyWorld::BunnyWorld(const BunnyWorldSettings& settings)
    : settings_(settings), scanner_(sensor_model::SensorSpec{}, sensor_sim::NoiseSettings{settings.noise, settings.seed, 3.0}) {
  auto mesh = scene::load_mesh(std::filesystem::path(VANTAGE_SOURCE_DIR) / "config/scenes/meshes/bunny.ply");
  if (!mesh) throw std::runtime_error("bunny mesh: " + mesh.error().describe());
  // y-up file to z-up world, scaled to object_size_m, footprint centred on base_center_m.
  Eigen::Matrix3f R;
  R << 1, 0, 0, 0, 0, -1, 0, 1, 0;
  for (auto& v : mesh->vertices) v = R * v;
  const Eigen::AlignedBox3f b = mesh->bounds();
  const float scale = static_cast<float>(settings.object_size_m) / b.sizes().maxCoeff();
  const Eigen::Vector3f foot((b.min().x() + b.max().x()) / 2, (b.min().y() + b.max().y()) / 2, b.min().z());
  for (auto& v : mesh->vertices) v = (v - foot) * scale + settings.base_center_m.cast<float>();
  object_ = *mesh;
  const Eigen::AlignedBox3f ob = object_.bounds();
  center_ = ob.center().cast<double>();
  roi_.min_m = ob.min().cast<double>() - Eigen::Vector3d::Constant(0.02);
  roi_.max_m = ob.max().cast<double>() + Eigen::Vector3d::Constant(0.02);
  roi_.min_m.z() = settings.base_center_m.z() + 0.004;  // the table top stays outside

  if (!scanner_.caster().add_static(object_)) throw std::runtime_error("add bunny");
  if (settings.table) {
    geometry::TriangleMesh table = scene::make_grid(1.2, 4);
    geometry::Pose T = geometry::Pose::Identity();
    T.translation() = settings.base_center_m;
    if (!scanner_.caster().add_static(table.transformed(T))) throw std::runtime_error("add table");
  }
}

std::vector<Eigen::Vector3f> BunnyWorld::ground_truth_samples(int count, std::uint64_t seed) const {
  std::vector<double> cum;
  double total = 0.0;
  for (const auto& t : object_.triangles) {
    const Eigen::Vector3f a = object_.vertices[static_cast<std::size_t>(t.x())];
    const Eigen::Vector3f b = object_.vertices[static_cast<std::size_t>(t.y())];
    const Eigen::Vector3f c = object_.vertices[static_cast<std::size_t>(t.z())];
    total += 0.5 * static_cast<double>((b - a).cross(c - a).norm());
    cum.push_back(total);
  }
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<Eigen::Vector3f> out;
  out.reserve(static_cast<std::size_t>(count));
  for (int i = 0; i < count; ++i) {
    const auto it = std::lower_bound(cum.begin(), cum.end(), u(rng) * total);
    const auto& t = object_.triangles[static_cast<std::size_t>(std::min<std::ptrdiff_t>(it - cum.begin(), static_cast<std::ptrdiff_t>(cum.size()) - 1))];
    double r1 = std::sqrt(u(rng)), r2 = u(rng);
    const Eigen::Vector3d a = object_.vertices[static_cast<std::size_t>(t.x())].cast<double>();
    const Eigen::Vector3d b = object_.vertices[static_cast<std::size_t>(t.y())].cast<double>();
    const Eigen::Vector3d c = object_.vertices[static_cast<std::size_t>(t.z())].cast<double>();
    out.push_back(((1 - r1) * a + r1 * (1 - r2) * b + r1 * r2 * c).cast<float>());
  }
  return out;
}

sensor_model::RangeImage BunnyWorld::scan(const View& view, std::uint64_t sequence) {
  sensor_sim::ReportedState reported;
  reported.sequence = sequence;
  reported.stamp_s = static_cast<double>(sequence);
  reported.T_world_sensor = view.T_reported;
  auto image = scanner_.scan(view.T_true, reported, {});
  if (!image) throw std::runtime_error("scan: " + image.error().describe());
  return *image;
}

ScanInput BunnyWorld::scan_input(const View& view, std::uint64_t sequence, const ImageFilterSettings& filter) {
  return scan_from_image(scan(view, sequence), scanner_.rays(), filter);
}

std::vector<geometry::Pose> ring_views(const Eigen::Vector3d& center, int count, double distance_m,
                                       double elevation_rad, double azimuth0_rad, double step_rad) {
  std::vector<geometry::Pose> out;
  for (int i = 0; i < count; ++i) {
    const double az = azimuth0_rad + step_rad * i;
    const Eigen::Vector3d dir(std::cos(elevation_rad) * std::cos(az), std::cos(elevation_rad) * std::sin(az),
                              std::sin(elevation_rad));
    const Eigen::Vector3d pos = center + distance_m * dir;
    out.push_back(geometry::look_along(pos, center - pos, 0.0));
  }
  return out;
}

geometry::Pose reported_pose(const geometry::Pose& T_true, const PoseErrorModel& m, std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  const Eigen::Vector3d dt(n(rng), n(rng), n(rng));
  const Eigen::Vector3d dr(n(rng), n(rng), n(rng));
  geometry::Pose noise = geometry::Pose::Identity();
  noise.translation() = m.noise_translation_m * dt;
  const Eigen::Vector3d w = m.noise_rotation_rad * dr;
  if (w.norm() > 0) noise.linear() = Eigen::AngleAxisd(w.norm(), w.normalized()).toRotationMatrix();
  return T_true * m.calibration * noise;
}

double coverage(const std::vector<Eigen::Vector3f>& truth, const std::vector<Eigen::Vector3f>& model, double radius_m) {
  std::unordered_map<std::uint64_t, std::vector<Eigen::Vector3f>> grid;
  const auto key = [&](const Eigen::Vector3i& c) {
    return (static_cast<std::uint64_t>(c.x() + (1 << 20)) << 42) | (static_cast<std::uint64_t>(c.y() + (1 << 20)) << 21) |
           static_cast<std::uint64_t>(c.z() + (1 << 20));
  };
  const auto cell = [&](const Eigen::Vector3f& p) {
    return Eigen::Vector3i((p.cast<double>() / radius_m).array().floor().cast<int>());
  };
  for (const auto& p : model) grid[key(cell(p))].push_back(p);
  const float r2 = static_cast<float>(radius_m * radius_m);
  std::size_t hit = 0;
  for (const auto& q : truth) {
    const Eigen::Vector3i c = cell(q);
    bool found = false;
    for (int dx = -1; dx <= 1 && !found; ++dx)
      for (int dy = -1; dy <= 1 && !found; ++dy)
        for (int dz = -1; dz <= 1 && !found; ++dz) {
          const auto it = grid.find(key(c + Eigen::Vector3i(dx, dy, dz)));
          if (it == grid.end()) continue;
          for (const auto& p : it->second)
            if ((p - q).squaredNorm() <= r2) {
              found = true;
              break;
            }
        }
    hit += found ? 1 : 0;
  }
  return truth.empty() ? 0.0 : static_cast<double>(hit) / static_cast<double>(truth.size());
}

}  // namespace vantage::registration::testing
