#include "vantage/config/yaml.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <fmt/format.h>
#include <ios>
#include <numbers>
#include <system_error>

namespace vantage::config {

struct Node::Impl {
  YAML::Node node;
};

Node::Node(std::filesystem::path file, std::string key_path, const YAML::Node& node)
    : file_(std::move(file)), key_path_(std::move(key_path)), impl_(new Impl{node}) {}

Node::Node(const Node& other)
    : file_(other.file_), key_path_(other.key_path_), impl_(new Impl{other.impl_->node}) {}

Node& Node::operator=(const Node& other) {
  if (this != &other) {
    file_ = other.file_;
    key_path_ = other.key_path_;
    impl_->node = other.impl_->node;
  }
  return *this;
}

Node::~Node() { delete impl_; }

Node Node::load_file(const std::filesystem::path& path) {
  std::error_code ec;
  const auto status = std::filesystem::status(path, ec);
  if (!std::filesystem::exists(status)) {
    throw ConfigError(fmt::format("{}: file not found", path.string()));
  }
  // A folder opens as a stream and then fails on the first read with std::ios_base::failure,
  // which no caller expects: refuse it here, by name.
  if (std::filesystem::is_directory(status)) {
    throw ConfigError(fmt::format("{}: is a folder, not a file", path.string()));
  }
  try {
    return Node(path, "", YAML::LoadFile(path.string()));
  } catch (const YAML::BadFile&) {
    throw ConfigError(fmt::format("{}: cannot be opened: {}", path.string(), std::strerror(errno)));
  } catch (const YAML::Exception& e) {
    throw ConfigError(fmt::format("{}: not valid YAML: {}", path.string(), e.what()));
  } catch (const std::ios_base::failure& e) {
    throw ConfigError(fmt::format("{}: cannot be read: {}", path.string(), e.code().message()));
  }
}

Node Node::parse(std::string_view text, std::string source_name) {
  try {
    return Node(source_name, "", YAML::Load(std::string(text)));
  } catch (const YAML::Exception& e) {
    throw ConfigError(fmt::format("{}: not valid YAML: {}", source_name, e.what()));
  }
}

void Node::fail(std::string_view problem) const {
  const std::string where = key_path_.empty() ? "(top level)" : key_path_;
  throw ConfigError(fmt::format("{}: {}: {} (value: {})", file_.string(), where, problem, text()));
}

std::string Node::text() const {
  if (!impl_->node.IsDefined() || impl_->node.IsNull()) return "<none>";
  YAML::Emitter out;
  out << YAML::Flow << impl_->node;
  // One line: a block-style map (kept as parsed) emits several.
  std::string s;
  for (const char* c = out.c_str(); *c != '\0'; ++c) {
    if (*c == '\n') {
      while (c[1] == ' ') ++c;
      s += ' ';
    } else {
      s += *c;
    }
  }
  if (s.size() > 80) s = s.substr(0, 77) + "...";
  return s;
}

bool Node::has(std::string_view key) const {
  return impl_->node.IsMap() && impl_->node[std::string(key)].IsDefined();
}

Node Node::operator[](std::string_view key) const {
  const std::string child_path = key_path_.empty() ? std::string(key) : key_path_ + "." + std::string(key);
  if (!impl_->node.IsMap()) fail("expected a map of keys");
  const YAML::Node child = impl_->node[std::string(key)];
  if (!child.IsDefined()) {
    throw ConfigError(fmt::format("{}: {}: missing required key", file_.string(), child_path));
  }
  return Node(file_, child_path, child);
}

std::optional<Node> Node::get(std::string_view key) const {
  if (!has(key)) return std::nullopt;
  return (*this)[key];
}

bool Node::is_map() const { return impl_->node.IsMap(); }
bool Node::is_sequence() const { return impl_->node.IsSequence(); }
std::size_t Node::size() const { return impl_->node.size(); }

Node Node::at(std::size_t index) const {
  if (!impl_->node.IsSequence()) fail("expected a list");
  if (index >= impl_->node.size()) fail(fmt::format("list has no element {}", index));
  return Node(file_, fmt::format("{}[{}]", key_path_, index), impl_->node[index]);
}

std::vector<std::string> Node::keys() const {
  std::vector<std::string> out;
  if (!impl_->node.IsMap()) return out;
  for (const auto& kv : impl_->node) {
    // A key that is a list or a map ("? [a, b]: 1") is YAML, but never one of ours; as<string>
    // would throw yaml-cpp's own exception past every caller (found by tests/fuzz).
    if (!kv.first.IsScalar()) fail(fmt::format("a key that is not a name (line {})", kv.first.Mark().line + 1));
    out.push_back(kv.first.as<std::string>());
  }
  return out;
}

void Node::expect_keys(std::initializer_list<std::string_view> allowed) const {
  if (!impl_->node.IsMap()) fail("expected a map of keys");
  for (const auto& key : keys()) {
    if (std::find(allowed.begin(), allowed.end(), key) == allowed.end()) {
      std::string list;
      for (auto a : allowed) list += (list.empty() ? "" : ", ") + std::string(a);
      const std::string child_path = key_path_.empty() ? key : key_path_ + "." + key;
      throw ConfigError(fmt::format("{}: {}: unknown key (allowed here: {})", file_.string(), child_path, list));
    }
  }
}

double Node::as_double() const {
  if (!impl_->node.IsScalar()) fail("expected a number");
  double v = 0.0;
  try {
    v = impl_->node.as<double>();
  } catch (const YAML::Exception&) {
    fail("expected a number");
  }
  if (!std::isfinite(v)) fail("expected a finite number");
  return v;
}

double Node::as_double(double lo, double hi) const {
  const double v = as_double();
  if (v < lo || v > hi) fail(fmt::format("must be within [{}, {}]", lo, hi));
  return v;
}

int Node::as_int() const {
  if (!impl_->node.IsScalar()) fail("expected an integer");
  try {
    return impl_->node.as<int>();
  } catch (const YAML::Exception&) {
    fail("expected an integer");
  }
}

int Node::as_int(int lo, int hi) const {
  const int v = as_int();
  if (v < lo || v > hi) fail(fmt::format("must be within [{}, {}]", lo, hi));
  return v;
}

bool Node::as_bool() const {
  if (!impl_->node.IsScalar()) fail("expected true or false");
  try {
    return impl_->node.as<bool>();
  } catch (const YAML::Exception&) {
    fail("expected true or false");
  }
}

std::string Node::as_string() const {
  if (!impl_->node.IsScalar()) fail("expected a string");
  return impl_->node.as<std::string>();
}

std::string Node::as_choice(std::initializer_list<std::string_view> choices) const {
  const std::string v = as_string();
  if (std::find(choices.begin(), choices.end(), v) == choices.end()) {
    std::string list;
    for (auto c : choices) list += (list.empty() ? "" : ", ") + std::string(c);
    fail(fmt::format("must be one of: {}", list));
  }
  return v;
}

std::vector<double> Node::as_doubles() const {
  if (!impl_->node.IsSequence()) fail("expected a list of numbers");
  std::vector<double> out;
  for (std::size_t i = 0; i < size(); ++i) out.push_back(at(i).as_double());
  return out;
}

Eigen::Vector3d Node::as_vector3() const {
  const auto v = as_doubles();
  if (v.size() != 3) fail("expected a list of 3 numbers");
  return {v[0], v[1], v[2]};
}

std::filesystem::path Node::as_path() const {
  std::filesystem::path p = as_string();
  if (p.is_relative() && !file_.empty() && file_.has_parent_path()) p = file_.parent_path() / p;
  return p.lexically_normal();
}

geometry::Pose Node::as_pose() const {
  expect_keys({"xyz", "rpy_deg"});
  const Eigen::Vector3d xyz = has("xyz") ? (*this)["xyz"].as_vector3() : Eigen::Vector3d::Zero();
  const Eigen::Vector3d rpy_deg = has("rpy_deg") ? (*this)["rpy_deg"].as_vector3() : Eigen::Vector3d::Zero();
  return geometry::from_xyz_rpy(xyz, rpy_deg * (std::numbers::pi / 180.0));
}

double Node::get_or(std::string_view key, double fallback) const {
  return has(key) ? (*this)[key].as_double() : fallback;
}
double Node::get_or(std::string_view key, double fallback, double lo, double hi) const {
  return has(key) ? (*this)[key].as_double(lo, hi) : fallback;
}
int Node::get_or(std::string_view key, int fallback) const { return has(key) ? (*this)[key].as_int() : fallback; }
bool Node::get_or(std::string_view key, bool fallback) const { return has(key) ? (*this)[key].as_bool() : fallback; }
std::string Node::get_or(std::string_view key, const std::string& fallback) const {
  return has(key) ? (*this)[key].as_string() : fallback;
}

std::filesystem::path source_root() {
  if (const char* env = std::getenv("VANTAGE_ROOT"); env != nullptr && *env != '\0') return env;
  return VANTAGE_SOURCE_DIR;
}

std::filesystem::path resolve(const std::filesystem::path& relative) {
  if (relative.is_absolute() || std::filesystem::exists(relative)) return relative;
  return source_root() / relative;
}

}  // namespace vantage::config
