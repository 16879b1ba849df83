#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "vantage/sensor_model/range_image.hpp"

namespace vs = vantage::sensor_model;

TEST(SensorModel, RaysAreUnitAndInsideTheConeExactlyWhenFlagged) {
  const vs::SensorSpec spec;
  const vs::RayTable rays(spec);
  ASSERT_EQ(rays.size(), 256 * 256);
  int inside = 0;
  for (int i = 0; i < rays.size(); ++i) {
    const Eigen::Vector3f d = rays.dir(i);
    EXPECT_NEAR(d.norm(), 1.0f, 1e-6f);
    const double angle = std::acos(std::clamp<double>(d.z(), -1.0, 1.0));
    if (rays.in_cone(i)) {
      ++inside;
      EXPECT_LE(angle, spec.fov_rad / 2 + 1e-6);
    } else {
      EXPECT_GT(angle, spec.fov_rad / 2 - 1e-6);
    }
  }
  // A disc inscribed in the square grid: pi/4 of the pixels, to within the rim's pixels.
  EXPECT_NEAR(inside, 256.0 * 256.0 * std::numbers::pi / 4.0, 2.0 * std::numbers::pi * 128.0);
  EXPECT_EQ(static_cast<int>(rays.cone_pixels().size()), inside);
}

TEST(SensorModel, PixelTowardsInvertsRayDirection) {
  vs::SensorSpec spec;
  spec.width = 96;
  spec.height = 64;  // not square: u and v must not be swapped
  int inside = 0;
  for (int v = 0; v < spec.height; ++v)
    for (int u = 0; u < spec.width; ++u) {
      const auto pixel = vs::pixel_towards(spec, vs::ray_direction(spec, u, v));
      if (!vs::in_cone(spec, u, v)) {
        EXPECT_FALSE(pixel.has_value()) << u << " " << v;
        continue;
      }
      ++inside;
      ASSERT_TRUE(pixel.has_value()) << u << " " << v;
      EXPECT_EQ(*pixel, v * spec.width + u);
    }
  EXPECT_GT(inside, 1000);
  EXPECT_FALSE(vs::pixel_towards(spec, -Eigen::Vector3d::UnitZ()).has_value());  // behind the sensor
}

TEST(SensorModel, EquidistantModelAngleGrowsLinearlyFromTheAxis) {
  vs::SensorSpec spec;
  spec.width = 5;
  spec.height = 5;
  spec.fov_rad = 0.5;
  // Pixel (2,2) is the axis; (4,2) is 2 pixels right: ax = (4.5/5 - 0.5) * 0.5 = 0.2 rad.
  EXPECT_LT((vs::ray_direction(spec, 2, 2) - Eigen::Vector3d::UnitZ()).norm(), 1e-15);
  const Eigen::Vector3d d = vs::ray_direction(spec, 4, 2);
  EXPECT_NEAR(std::acos(d.z()), 0.2, 1e-12);
  EXPECT_GT(d.x(), 0.0);  // x right
  EXPECT_NEAR(d.y(), 0.0, 1e-15);
  EXPECT_GT(vs::ray_direction(spec, 2, 4).y(), 0.0);  // y down: larger rows
}

TEST(SensorModel, ValidateRejectsWrongSizeAndBadPose) {
  vs::RangeImage image;
  image.ranges_m.assign(256 * 256, std::numeric_limits<float>::infinity());
  EXPECT_TRUE(image.validate().has_value());
  image.ranges_m.pop_back();
  auto bad = image.validate();
  ASSERT_FALSE(bad.has_value());
  EXPECT_NE(bad.error().message.find("width x height"), std::string::npos);
  image.ranges_m.push_back(1.0f);
  image.T_world_sensor.translation().x() = std::nan("");
  EXPECT_FALSE(image.validate().has_value());
}

TEST(SensorModel, PointsLieAlongTheirRaysAtTheirRange) {
  vs::RangeImage image;
  const vs::RayTable rays(image.spec);
  image.ranges_m.assign(256 * 256, std::numeric_limits<float>::quiet_NaN());
  for (int i : rays.cone_pixels()) image.ranges_m[static_cast<std::size_t>(i)] = 1.5f;
  image.T_world_sensor.translation() = Eigen::Vector3d(1, 0, 0);
  const auto points = vs::to_points(image, rays);
  ASSERT_EQ(points.size(), rays.cone_pixels().size());
  for (const auto& p : points) EXPECT_NEAR((p.point - Eigen::Vector3f(1, 0, 0)).norm(), 1.5f, 1e-5f);
}
