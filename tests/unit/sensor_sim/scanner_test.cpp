// Ground-truth tests of the simulated range scanner: planes at known distances and tilts.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>

#include "vantage/scene/primitives.hpp"
#include "vantage/sensor_sim/scanner.hpp"

namespace vantage::sensor_sim {
namespace {

using geometry::Pose;
using sensor_model::SensorSpec;

constexpr double kDeg = std::numbers::pi / 180.0;

NoiseSettings no_noise() {
  NoiseSettings n;
  n.enabled = false;
  return n;
}

// A large square facing the sensor, whose normal makes `tilt_rad` with the optical axis
// (rotation about the sensor's x axis), at `distance_m` along the axis. Sensor at the identity.
Pose plane_pose(double distance_m, double tilt_rad) {
  Pose T = Pose::Identity();
  T.translation() = Eigen::Vector3d(0, 0, distance_m);
  T.linear() = Eigen::AngleAxisd(tilt_rad, Eigen::Vector3d::UnitX()).toRotationMatrix();
  return T;
}

// Exact range to the plane through plane_pose along the unit ray d (sensor at origin).
double plane_range(const Pose& T_plane, const Eigen::Vector3d& d) {
  const Eigen::Vector3d n = T_plane.linear().col(2);
  return n.dot(T_plane.translation()) / n.dot(d);
}

double incidence(const Pose& T_plane, const Eigen::Vector3d& d) {
  return std::acos(std::abs(T_plane.linear().col(2).dot(d)));
}

TEST(Scanner, PlaneAtKnownDistanceEveryValidPixel) {
  for (double distance : {0.3, 1.0, 2.5}) {
    Scanner scanner(SensorSpec{}, no_noise());
    const Pose T_plane = plane_pose(distance, 0.0);
    ASSERT_TRUE(scanner.caster().add_static(scene::make_grid(20.0, 4).transformed(T_plane)));
    ScanStats stats;
    auto image = scanner.scan(Pose::Identity(), ReportedState{}, {}, &stats);
    ASSERT_TRUE(image) << image.error().message;
    const auto& rays = scanner.rays();
    int valid = 0;
    for (int i = 0; i < rays.size(); ++i) {
      const float r = image->ranges_m[static_cast<std::size_t>(i)];
      if (!rays.in_cone(i)) {
        EXPECT_TRUE(std::isnan(r)) << i;
        continue;
      }
      ASSERT_TRUE(std::isfinite(r)) << "pixel " << i << " distance " << distance;
      EXPECT_NEAR(r, plane_range(T_plane, rays.dir(i).cast<double>().normalized()), 1e-4);
      ++valid;
    }
    EXPECT_EQ(valid, static_cast<int>(rays.cone_pixels().size()));
    EXPECT_EQ(stats.valid, valid);
    EXPECT_EQ(stats.in_cone, valid);
  }
}

TEST(Scanner, ValidPixelsFormCircleOfApexAngle) {
  for (double fov_deg : {45.0, 30.0, 60.0}) {
    SensorSpec spec;
    spec.fov_rad = fov_deg * kDeg;
    Scanner scanner(spec, no_noise());
    ASSERT_TRUE(scanner.caster().add_static(scene::make_grid(20.0).transformed(plane_pose(1.0, 0.0))));
    auto image = scanner.scan(Pose::Identity(), ReportedState{}, {});
    ASSERT_TRUE(image);
    const double pixel_rad = spec.fov_rad / spec.width;
    double max_t = 0.0;
    int valid = 0;
    for (int v = 0; v < spec.height; ++v) {
      for (int u = 0; u < spec.width; ++u) {
        const auto [ax, ay] = sensor_model::pixel_angles(spec, u, v);
        const double t = std::hypot(ax, ay);
        const bool finite = std::isfinite(image->at(u, v));
        EXPECT_EQ(finite, t <= spec.fov_rad / 2) << u << "," << v;
        if (finite) {
          ++valid;
          max_t = std::max(max_t, std::acos(std::clamp(double(scanner.rays().dir(v * spec.width + u).z()), -1.0, 1.0)));
        }
      }
    }
    // The pattern is a disc: its area in pixels matches pi r^2 to a ring of pixels, and its edge
    // lies within one pixel of the half apex angle.
    const double radius_px = spec.width / 2.0;
    EXPECT_NEAR(valid, std::numbers::pi * radius_px * radius_px, 2.0 * std::numbers::pi * radius_px);
    EXPECT_NEAR(max_t, spec.fov_rad / 2, pixel_rad);
  }
}

TEST(Scanner, BreakdownAngleGivesNaN) {
  SensorSpec spec;
  spec.breakdown_angle_rad = 70.0 * kDeg;
  Scanner scanner(spec, no_noise());
  const Pose T_plane = plane_pose(1.0, 70.0 * kDeg);  // incidence spans ~47.5..92.5 deg over the cone
  ASSERT_TRUE(scanner.caster().add_static(scene::make_grid(40.0).transformed(T_plane)));
  ScanStats stats;
  auto image = scanner.scan(Pose::Identity(), ReportedState{}, {}, &stats);
  ASSERT_TRUE(image);
  int grazing = 0, valid = 0;
  for (int i : scanner.rays().cone_pixels()) {
    const Eigen::Vector3d d = scanner.rays().dir(i).cast<double>().normalized();
    const double inc = incidence(T_plane, d);
    const float r = image->ranges_m[static_cast<std::size_t>(i)];
    if (std::abs(inc - spec.breakdown_angle_rad) < 1e-3) continue;  // float rounding at the edge
    const double range = plane_range(T_plane, d);
    if (range < 0 || range > spec.max_range_m) continue;  // beyond the plane's horizon
    if (inc > spec.breakdown_angle_rad) {
      EXPECT_TRUE(std::isnan(r)) << i << " incidence " << inc / kDeg;
      ++grazing;
    } else {
      EXPECT_NEAR(r, range, 1e-4) << i;
      ++valid;
    }
  }
  EXPECT_GT(grazing, 1000);
  EXPECT_GT(valid, 1000);
  EXPECT_GE(stats.grazing, grazing);
}

TEST(Scanner, MaxAndMinRange) {
  SensorSpec spec;
  spec.max_range_m = 3.0;
  spec.min_range_m = 0.06;
  // Beyond max range: every pixel +Inf.
  {
    Scanner scanner(spec, no_noise());
    ASSERT_TRUE(scanner.caster().add_static(scene::make_grid(20.0).transformed(plane_pose(3.5, 0.0))));
    auto image = scanner.scan(Pose::Identity(), ReportedState{}, {});
    ASSERT_TRUE(image);
    for (int i : scanner.rays().cone_pixels()) {
      const float r = image->ranges_m[static_cast<std::size_t>(i)];
      EXPECT_TRUE(std::isinf(r) && r > 0) << i;
    }
  }
  // Plane at 2.9 m: the centre returns, the rim (2.9 / cos 22.5 deg = 3.14 m) does not.
  {
    Scanner scanner(spec, no_noise());
    const Pose T_plane = plane_pose(2.9, 0.0);
    ASSERT_TRUE(scanner.caster().add_static(scene::make_grid(20.0).transformed(T_plane)));
    auto image = scanner.scan(Pose::Identity(), ReportedState{}, {});
    ASSERT_TRUE(image);
    int inf = 0, finite = 0;
    for (int i : scanner.rays().cone_pixels()) {
      const double range = plane_range(T_plane, scanner.rays().dir(i).cast<double>().normalized());
      if (std::abs(range - spec.max_range_m) < 1e-4) continue;
      const float r = image->ranges_m[static_cast<std::size_t>(i)];
      if (range > spec.max_range_m) {
        EXPECT_TRUE(std::isinf(r) && r > 0) << i;
        ++inf;
      } else {
        EXPECT_NEAR(r, range, 1e-4);
        ++finite;
      }
    }
    EXPECT_GT(inf, 1000);
    EXPECT_GT(finite, 1000);
  }
  // Nothing at all: +Inf; closer than min range: -Inf.
  {
    Scanner scanner(spec, no_noise());
    auto image = scanner.scan(Pose::Identity(), ReportedState{}, {});
    ASSERT_TRUE(image);
    for (int i : scanner.rays().cone_pixels()) EXPECT_EQ(image->ranges_m[static_cast<std::size_t>(i)], std::numeric_limits<float>::infinity());
    ASSERT_TRUE(scanner.caster().add_static(scene::make_grid(20.0).transformed(plane_pose(0.05, 0.0))));
    image = scanner.scan(Pose::Identity(), ReportedState{}, {});
    ASSERT_TRUE(image);
    for (int i : scanner.rays().cone_pixels()) EXPECT_EQ(image->ranges_m[static_cast<std::size_t>(i)], -std::numeric_limits<float>::infinity());
  }
}

// Residual statistics at a near (sigma = 10 mm / 3) and a far (sigma = 1 % r / 3) distance.
TEST(Scanner, NoiseStatisticsFollowUrg04lxModel) {
  for (double distance : {0.6, 2.0}) {
    SensorSpec spec;
    Scanner scanner(spec, NoiseSettings{});
    const Pose T_plane = plane_pose(distance, 0.0);
    ASSERT_TRUE(scanner.caster().add_static(scene::make_grid(20.0).transformed(T_plane)));
    for (std::uint64_t seq = 0; seq < 5; ++seq) {
      ReportedState rep;
      rep.sequence = seq;
      auto image = scanner.scan(Pose::Identity(), rep, {});
      ASSERT_TRUE(image);
      double sum = 0, sum_sq = 0, max_abs = 0;
      int n = 0;
      for (int i : scanner.rays().cone_pixels()) {
        const double truth = plane_range(T_plane, scanner.rays().dir(i).cast<double>().normalized());
        const double e = (image->ranges_m[static_cast<std::size_t>(i)] - truth) / spec.noise_sigma_m(truth);
        sum += e;
        sum_sq += e * e;
        max_abs = std::max(max_abs, std::abs(e));
        ++n;
      }
      const double mean = sum / n, sd = std::sqrt(sum_sq / n - mean * mean);
      // ~51k samples: the mean of unit normals is within 0.02 (4.5 sigma); a normal clipped at
      // 3 sigma has sd 0.9866.
      EXPECT_NEAR(mean, 0.0, 0.02) << distance;
      EXPECT_NEAR(sd, 0.9866, 0.015) << distance;
      EXPECT_LE(max_abs, 3.0 + 1e-3) << distance;  // the +-10 mm / 1 % bound holds
    }
  }
}

TEST(Scanner, NoiseIsSeededAndReproducible) {
  Scanner a(SensorSpec{}, NoiseSettings{});
  Scanner b(SensorSpec{}, NoiseSettings{});
  const auto plane = scene::make_grid(20.0).transformed(plane_pose(1.5, 0.0));
  ASSERT_TRUE(a.caster().add_static(plane));
  ASSERT_TRUE(b.caster().add_static(plane));
  ReportedState r1, r2;
  r1.sequence = 7;
  r2.sequence = 8;
  auto i1 = a.scan(Pose::Identity(), r1, {});
  auto i1b = b.scan(Pose::Identity(), r1, {});
  auto i2 = a.scan(Pose::Identity(), r2, {});
  ASSERT_TRUE(i1 && i1b && i2);
  int same = 0, differ = 0;
  for (int i : a.rays().cone_pixels()) {
    const auto k = static_cast<std::size_t>(i);
    EXPECT_EQ(i1->ranges_m[k], i1b->ranges_m[k]);
    (i1->ranges_m[k] == i2->ranges_m[k] ? same : differ)++;
  }
  EXPECT_GT(differ, same * 10);
}

TEST(Scanner, StampsReportedPoseCastsFromTruePose) {
  Scanner scanner(SensorSpec{}, no_noise());
  ASSERT_TRUE(scanner.caster().add_static(scene::make_grid(20.0).transformed(plane_pose(1.0, 0.0))));
  Pose T_true = Pose::Identity();
  T_true.translation() = Eigen::Vector3d(0.1, -0.2, 0.25);  // 0.75 m from the plane
  ReportedState rep;
  rep.sequence = 42;
  rep.stamp_s = 12.5;
  rep.T_world_sensor = Pose::Identity();
  rep.T_world_sensor.translation() = Eigen::Vector3d(0.103, -0.2, 0.25);
  rep.joints_rad << 0.1, 0.2, 0.3, 0.4, 0.5, 0.6;
  auto image = scanner.scan(T_true, rep, {});
  ASSERT_TRUE(image);
  EXPECT_EQ(image->sequence, 42u);
  EXPECT_EQ(image->stamp_s, 12.5);
  EXPECT_TRUE(image->T_world_sensor.isApprox(rep.T_world_sensor));
  EXPECT_EQ(image->joints_rad, rep.joints_rad);
  const int centre = 128 * 256 + 128;
  EXPECT_NEAR(image->ranges_m[centre], 0.75 / scanner.rays().dir(centre).normalized().z(), 1e-4);
  EXPECT_TRUE(image->validate());
}

TEST(Scanner, DynamicMeshesArePlacedAndHidden) {
  Scanner scanner(SensorSpec{}, no_noise());
  ASSERT_TRUE(scanner.caster().add_static(scene::make_grid(20.0).transformed(plane_pose(2.0, 0.0))));
  auto link = scanner.caster().add_dynamic(scene::make_box({0.05, 0.05, 0.05}));
  ASSERT_TRUE(link);
  const int centre = 128 * 256 + 128;
  // Hidden until placed: the plane is seen.
  auto image = scanner.scan(Pose::Identity(), ReportedState{}, {});
  ASSERT_TRUE(image);
  EXPECT_NEAR(image->ranges_m[centre], 2.0 / scanner.rays().dir(centre).normalized().z(), 1e-4);
  // Placed at 1 m, rotated (the normal must follow the instance): its front face at 0.95 m.
  Pose T = Pose::Identity();
  T.translation() = Eigen::Vector3d(0, 0, 1.0);
  T.linear() = Eigen::AngleAxisd(std::numbers::pi / 2, Eigen::Vector3d::UnitY()).toRotationMatrix();
  const DynamicPose placed[] = {{*link, T}};
  ScanStats stats;
  image = scanner.scan(Pose::Identity(), ReportedState{}, placed, &stats);
  ASSERT_TRUE(image);
  EXPECT_NEAR(image->ranges_m[centre], 0.95 / scanner.rays().dir(centre).normalized().z(), 1e-4);
  EXPECT_GT(stats.robot_hits, 100);
  // Moved away: the plane again.
  T.translation() = Eigen::Vector3d(5, 0, 1.0);
  const DynamicPose moved[] = {{*link, T}};
  image = scanner.scan(Pose::Identity(), ReportedState{}, moved, &stats);
  ASSERT_TRUE(image);
  EXPECT_NEAR(image->ranges_m[centre], 2.0 / scanner.rays().dir(centre).normalized().z(), 1e-4);
  EXPECT_EQ(stats.robot_hits, 0);
  // Bad ids and poses are rejected.
  const DynamicPose bad_id[] = {{99, T}};
  EXPECT_FALSE(scanner.scan(Pose::Identity(), ReportedState{}, bad_id));
  const DynamicPose static_id[] = {{0, T}};
  EXPECT_FALSE(scanner.scan(Pose::Identity(), ReportedState{}, static_id));
  Pose nan_pose = T;
  nan_pose.translation().x() = std::numeric_limits<double>::quiet_NaN();
  const DynamicPose bad_pose[] = {{*link, nan_pose}};
  EXPECT_FALSE(scanner.scan(Pose::Identity(), ReportedState{}, bad_pose));
  EXPECT_FALSE(scanner.scan(nan_pose, ReportedState{}, {}));
}

TEST(RayCaster, SegmentsAndCrossings) {
  RayCaster caster;
  ASSERT_TRUE(caster.add_static(scene::make_box({0.5, 0.5, 0.5})));
  EXPECT_FALSE(caster.segment_clear({-2, 0, 0}, {2, 0, 0}, 1e-3f));
  EXPECT_TRUE(caster.segment_clear({-2, 0, 1}, {2, 0, 1}, 1e-3f));
  EXPECT_EQ(caster.count_crossings({-2, 0.1f, 0.2f}, {1, 0, 0}, 10.0f), 2);
  EXPECT_EQ(caster.count_crossings({0, 0.1f, 0.2f}, {1, 0, 0}, 10.0f), 1);  // inside: odd
  EXPECT_EQ(caster.triangle_count(), 12u);
  geometry::TriangleMesh broken = scene::make_box({1, 1, 1});
  broken.triangles[0][1] = 8;
  EXPECT_FALSE(caster.add_static(broken));
}

}  // namespace
}  // namespace vantage::sensor_sim

#include "vantage/sensor_sim/scan_io.hpp"
#include <unistd.h>

namespace vantage::sensor_sim {
namespace {

TEST(ScanIo, RoundTrip) {
  Scanner scanner(SensorSpec{}, NoiseSettings{});
  ASSERT_TRUE(scanner.caster().add_static(scene::make_grid(20.0).transformed(plane_pose(1.2, 0.3))));
  ASSERT_TRUE(scanner.caster().add_static(scene::make_box({0.01, 0.01, 0.01}).transformed(plane_pose(0.04, 0.0))));
  ReportedState rep;
  rep.sequence = 9;
  rep.stamp_s = 1234.5;
  rep.T_world_sensor = plane_pose(0.01, 0.2);
  rep.joints_rad << 1, 2, 3, -1, -2, -3;
  auto image = scanner.scan(Pose::Identity(), rep, {});
  ASSERT_TRUE(image);
  const auto prefix = std::filesystem::temp_directory_path() / ("vantage_scan_io_" + std::to_string(::getpid())) / "scan";
  ASSERT_TRUE(write_scan(prefix, *image));
  auto back = read_scan(prefix);
  ASSERT_TRUE(back) << back.error().message;
  EXPECT_EQ(back->sequence, 9u);
  EXPECT_EQ(back->stamp_s, 1234.5);
  EXPECT_EQ(back->joints_rad, rep.joints_rad);
  EXPECT_TRUE(back->T_world_sensor.isApprox(rep.T_world_sensor, 1e-15));
  EXPECT_EQ(back->spec.fov_rad, image->spec.fov_rad);
  ASSERT_EQ(back->ranges_m.size(), image->ranges_m.size());
  int kinds[4] = {0, 0, 0, 0};  // finite, +inf, -inf, nan
  for (std::size_t i = 0; i < image->ranges_m.size(); ++i) {
    const float a = image->ranges_m[i], b = back->ranges_m[i];
    ASSERT_TRUE((std::isnan(a) && std::isnan(b)) || a == b) << i;
    ++kinds[std::isnan(a) ? 3 : std::isinf(a) ? (a > 0 ? 1 : 2) : 0];
  }
  EXPECT_GT(kinds[0], 0);
  EXPECT_GT(kinds[2], 0);
  EXPECT_GT(kinds[3], 0);
  EXPECT_TRUE(std::filesystem::exists(prefix.string() + ".ply"));
  EXPECT_EQ(read_scan(prefix.parent_path() / "none").error().code, ErrorCode::kNotFound);
  std::filesystem::remove_all(prefix.parent_path());
}

}  // namespace
}  // namespace vantage::sensor_sim
