#include <gtest/gtest.h>
#include <linux/capability.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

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

// f's error with the capabilities that override file modes out of this thread's effective set:
// root is then refused a file of mode 000 as any user is. They are put back after.
std::string error_as_unprivileged(auto&& f) {
  __user_cap_header_struct header{_LINUX_CAPABILITY_VERSION_3, 0};
  __user_cap_data_struct data[2]{};
  if (syscall(SYS_capget, &header, data) != 0) return "capget failed";
  const auto saved = data[0].effective;
  data[0].effective &= ~((1u << CAP_DAC_OVERRIDE) | (1u << CAP_DAC_READ_SEARCH));
  if (syscall(SYS_capset, &header, data) != 0) return "capset failed";
  std::string error = error_of(f);
  data[0].effective = saved;
  syscall(SYS_capset, &header, data);
  return error;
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

// A key that is a list or a map is YAML, never one of ours: a ConfigError naming the file and the
// line, not yaml-cpp's own exception past every caller (found by tests/fuzz: fuzz_scene).
TEST(Config, KeysThatAreNotNamesAreRefusedByName) {
  const Node root = Node::parse("name: x\n? [a, b]\n: 1\n", "scene.yaml");
  const std::string error = error_of([&] { root.expect_keys({"name"}); });
  EXPECT_NE(error.find("scene.yaml"), std::string::npos) << error;
  EXPECT_NE(error.find("a key that is not a name (line 2)"), std::string::npos) << error;
  EXPECT_NE(error_of([&] { (void)root.keys(); }).find("not a name"), std::string::npos);
}

TEST(Config, RelativePathsResolveAgainstTheFile) {
  const Node root = Node::parse("mesh: meshes/bunny.ply\n", "/tmp/scenes/bunny.yaml");
  EXPECT_EQ(root["mesh"].as_path(), std::filesystem::path("/tmp/scenes/meshes/bunny.ply"));
}

// A folder or an unreadable file is a clear ConfigError naming it (a folder once escaped as an
// uncaught std::ios_base::failure from the YAML reader and aborted three services).
TEST(Config, FoldersAndUnreadableFilesAreRefusedByName) {
  const auto dir = std::filesystem::temp_directory_path() / ("vantage_config_test_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir / "scene.yaml");
  const std::string folder = error_of([&] { Node::load_file(dir / "scene.yaml"); });
  EXPECT_NE(folder.find((dir / "scene.yaml").string()), std::string::npos) << folder;
  EXPECT_NE(folder.find("is a folder, not a file"), std::string::npos) << folder;
  const auto file = dir / "locked.yaml";
  { std::ofstream(file) << "a: 1\n"; }
  std::filesystem::permissions(file, std::filesystem::perms::none);
  EXPECT_NE(error_as_unprivileged([&] { Node::load_file(file); }).find("locked.yaml: cannot be opened: Permission denied"),
            std::string::npos);
  std::filesystem::remove_all(dir);
}
