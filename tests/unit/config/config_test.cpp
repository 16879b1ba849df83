#include <gtest/gtest.h>

#include "vantage/config/yaml.hpp"

using vantage::ConfigError;
using vantage::config::Node;

namespace {
std::string error_of(auto&& f) {
  try {
    f();
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST(Config, ReadsValuesAndPoses) {
  const Node root = Node::parse("sensor: {fov_deg: 45, width: 256}\npose: {xyz: [1, 2, 3], rpy_deg: [0, 0, 90]}\n",
                                "scene.yaml");
  EXPECT_DOUBLE_EQ(root["sensor"]["fov_deg"].as_double(1, 179), 45.0);
  EXPECT_EQ(root["sensor"]["width"].as_int(), 256);
  const auto pose = root["pose"].as_pose();
  EXPECT_NEAR(pose.translation().y(), 2.0, 1e-15);
  EXPECT_NEAR((pose.linear() * Eigen::Vector3d::UnitX() - Eigen::Vector3d::UnitY()).norm(), 0.0, 1e-12);
  EXPECT_EQ(root["sensor"].get_or("height", 128), 128);
}

TEST(Config, ErrorsNameFileKeyAndValue) {
  const Node root = Node::parse("sensor: {fov_deg: 400, width: abc, typo: 1}\n", "scene.yaml");
  const std::string range = error_of([&] { root["sensor"]["fov_deg"].as_double(1, 179); });
  EXPECT_NE(range.find("scene.yaml"), std::string::npos);
  EXPECT_NE(range.find("sensor.fov_deg"), std::string::npos);
  EXPECT_NE(range.find("400"), std::string::npos);
  EXPECT_NE(error_of([&] { root["sensor"]["width"].as_int(); }).find("sensor.width"), std::string::npos);
  EXPECT_NE(error_of([&] { root["sensor"]["height"]; }).find("missing required key"), std::string::npos);
  const std::string unknown = error_of([&] { root["sensor"].expect_keys({"fov_deg", "width"}); });
  EXPECT_NE(unknown.find("sensor.typo"), std::string::npos);
  EXPECT_NE(error_of([] { Node::load_file("/nonexistent/x.yaml"); }).find("file not found"), std::string::npos);
  EXPECT_NE(error_of([] { Node::parse("a: [1, 2", "broken.yaml"); }).find("broken.yaml"), std::string::npos);
}

TEST(Config, RelativePathsResolveAgainstTheFile) {
  const Node root = Node::parse("mesh: meshes/bunny.ply\n", "/tmp/scenes/bunny.yaml");
  EXPECT_EQ(root["mesh"].as_path(), std::filesystem::path("/tmp/scenes/meshes/bunny.ply"));
}
