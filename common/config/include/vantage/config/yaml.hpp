#pragma once
// Reading YAML settings files into plain settings structs. Every failure throws ConfigError with
// the file, the key path (e.g. "sensor.fov_deg") and the offending value, so a user can fix the
// file without reading code. Unknown keys are errors too: a typo must not silently keep a default.

#include <filesystem>
#include <initializer_list>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "vantage/core/error.hpp"
#include "vantage/geometry/geometry.hpp"

namespace YAML {
class Node;
}

namespace vantage::config {

/// A node of a loaded YAML document that knows where it came from.
class Node {
 public:
  /// Loads `path`; throws ConfigError if the file is missing or not valid YAML.
  static Node load_file(const std::filesystem::path& path);
  /// Parses `text` as if it were the file `source_name` (for tests and embedded defaults).
  static Node parse(std::string_view text, std::string source_name = "<string>");

  Node(const Node&);
  Node& operator=(const Node&);
  ~Node();

  bool has(std::string_view key) const;
  /// The child `key`; throws ConfigError naming the key if it is missing.
  Node operator[](std::string_view key) const;
  std::optional<Node> get(std::string_view key) const;

  bool is_map() const;
  bool is_sequence() const;
  std::size_t size() const;
  Node at(std::size_t index) const;
  std::vector<std::string> keys() const;

  /// Throws ConfigError if this map has a key not in `allowed`.
  void expect_keys(std::initializer_list<std::string_view> allowed) const;

  double as_double() const;
  /// A finite number within [lo, hi].
  double as_double(double lo, double hi) const;
  int as_int() const;
  int as_int(int lo, int hi) const;
  bool as_bool() const;
  std::string as_string() const;
  /// One of `choices`; the error lists them.
  std::string as_choice(std::initializer_list<std::string_view> choices) const;
  Eigen::Vector3d as_vector3() const;
  std::vector<double> as_doubles() const;
  /// A path; relative paths resolve against the folder of the file it came from.
  std::filesystem::path as_path() const;
  /// `{xyz: [x, y, z], rpy_deg: [r, p, y]}` (either key optional).
  geometry::Pose as_pose() const;

  /// Optional values with a default.
  double get_or(std::string_view key, double fallback) const;
  double get_or(std::string_view key, double fallback, double lo, double hi) const;
  int get_or(std::string_view key, int fallback) const;
  bool get_or(std::string_view key, bool fallback) const;
  std::string get_or(std::string_view key, const std::string& fallback) const;

  const std::filesystem::path& file() const { return file_; }
  const std::string& key_path() const { return key_path_; }
  /// The node's text, for error messages.
  std::string text() const;

  /// Throws ConfigError: "<file>: <key>: <problem> (value: <text>)".
  [[noreturn]] void fail(std::string_view problem) const;

 private:
  Node(std::filesystem::path file, std::string key_path, const YAML::Node& node);
  std::filesystem::path file_;
  std::string key_path_;
  struct Impl;
  Impl* impl_;
};

/// The source tree's root (compiled in), used to find config/ when run from the build tree.
/// The environment variable VANTAGE_ROOT overrides it.
std::filesystem::path source_root();
/// `relative` under source_root() unless it is absolute or exists as given.
std::filesystem::path resolve(const std::filesystem::path& relative);

}  // namespace vantage::config
