#include "vantage/scene/scene.hpp"

#include <algorithm>
#include <cmath>
#include <fmt/format.h>
#include <numbers>
#include <system_error>

#include "vantage/config/yaml.hpp"
#include "vantage/scene/mesh_io.hpp"
#include "vantage/scene/primitives.hpp"

namespace vantage::scene {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
using config::Node;
using geometry::Pose;
using geometry::TriangleMesh;

// ---- workspace and ROI -------------------------------------------------------------------------

Eigen::Vector3d vector3_or_scalar(const Node& n) {
  if (n.is_sequence()) return n.as_vector3();
  const double s = n.as_double();
  return Eigen::Vector3d::Constant(s);
}

Workspace parse_workspace(const Node& n) {
  n.expect_keys({"origin_m", "size_m", "voxel_m"});
  Workspace w;
  if (n.has("origin_m")) w.origin_m = n["origin_m"].as_vector3();
  if (n.has("size_m")) {
    w.size_m = vector3_or_scalar(n["size_m"]);
    if ((w.size_m.array() <= 0.0).any()) n["size_m"].fail("sizes must be > 0");
  }
  if (n.has("voxel_m")) w.voxel_m = n["voxel_m"].as_double(1e-4, 1.0);
  for (int k = 0; k < 3; ++k) {
    const double cells = w.size_m[k] / w.voxel_m;
    if (std::abs(cells - std::round(cells)) > 1e-6 * cells) {
      n.fail(fmt::format("size_m {} is not a whole number of voxels of {} m", w.size_m[k], w.voxel_m));
    }
    if (cells > 4096) n.fail(fmt::format("{} voxels along one axis: more than 4096", cells));
  }
  return w;
}

RegionOfInterest parse_roi(const Node& n, const Workspace& w) {
  n.expect_keys({"center_m", "radius_m", "half_extents_m", "view_radii_m"});
  RegionOfInterest roi;
  roi.center_m = n["center_m"].as_vector3();
  if (!n.has("radius_m") && !n.has("half_extents_m")) n.fail("needs radius_m or half_extents_m");
  if (n.has("half_extents_m")) {
    roi.half_extents_m = n["half_extents_m"].as_vector3();
    if ((roi.half_extents_m->array() <= 0.0).any()) n["half_extents_m"].fail("half extents must be > 0");
    roi.radius_m = roi.half_extents_m->norm();
  }
  if (n.has("radius_m")) roi.radius_m = n["radius_m"].as_double(1e-3, 10.0);
  if (n.has("view_radii_m")) {
    roi.view_radii_m = n["view_radii_m"].as_doubles();
    if (roi.view_radii_m.empty()) n["view_radii_m"].fail("needs at least one radius");
    for (double r : roi.view_radii_m)
      if (!(r > 0.0 && r < 10.0)) n["view_radii_m"].fail("radii must be in (0, 10) m");
  }
  if (!w.contains(roi.center_m)) n["center_m"].fail("the ROI centre lies outside the workspace");
  const Eigen::Vector3d h = roi.half_extents_m.value_or(Eigen::Vector3d::Constant(roi.radius_m));
  if (!w.box().contains(roi.center_m - h) || !w.box().contains(roi.center_m + h)) {
    n.fail("the region of interest reaches outside the workspace");
  }
  return roi;
}

// ---- bodies --------------------------------------------------------------------------------------

// Rotation that takes the file's up axis to +z.
Eigen::Matrix3d up_rotation(const std::string& up) {
  if (up == "y") return Eigen::AngleAxisd(std::numbers::pi / 2, Eigen::Vector3d::UnitX()).toRotationMatrix();
  if (up == "x") return Eigen::AngleAxisd(-std::numbers::pi / 2, Eigen::Vector3d::UnitY()).toRotationMatrix();
  return Eigen::Matrix3d::Identity();
}

void check_exclusive(const Node& n, std::string_view a, std::string_view b) {
  if (n.has(a) && n.has(b)) n.fail(fmt::format("give {} or {}, not both", a, b));
}

// One shape in its own frame (no pose applied). `load` false: validate only.
TriangleMesh parse_shape(const Node& n, bool load) {
  std::string shape;
  if (n.has("shape")) {
    shape = n["shape"].as_choice({"box", "cylinder", "sphere", "mesh"});
  } else if (n.has("mesh")) {
    shape = "mesh";
  } else {
    n.fail("needs a shape (box, cylinder, sphere, mesh), a mesh file, or parts");
  }
  auto only = [&](std::initializer_list<std::string_view> extra) {
    std::vector<std::string_view> allowed = {"name", "shape", "pose"};
    allowed.insert(allowed.end(), extra.begin(), extra.end());
    for (const auto& key : n.keys()) {
      if (std::find(allowed.begin(), allowed.end(), key) == allowed.end()) {
        std::string list;
        for (auto a : allowed) list += (list.empty() ? "" : ", ") + std::string(a);
        throw ConfigError(fmt::format("{}: {}.{}: unknown key for shape {} (allowed here: {})", n.file().string(),
                                      n.key_path(), key, shape, list));
      }
    }
  };
  if (shape == "box") {
    only({"size_m"});
    const Eigen::Vector3d size = n["size_m"].as_vector3();
    if ((size.array() <= 0.0).any()) n["size_m"].fail("sizes must be > 0");
    return make_box(size / 2);
  }
  if (shape == "cylinder") {
    only({"radius_m", "height_m", "segments"});
    const double r = n["radius_m"].as_double(1e-4, 100.0);
    const double h = n["height_m"].as_double(1e-4, 100.0);
    return make_cylinder(r, h, n.has("segments") ? n["segments"].as_int(3, 1024) : 32);
  }
  if (shape == "sphere") {
    only({"radius_m", "subdivisions"});
    const double r = n["radius_m"].as_double(1e-4, 100.0);
    return make_sphere(r, n.has("subdivisions") ? n["subdivisions"].as_int(0, 6) : 3);
  }
  only({"mesh", "scale", "target_size_m", "up_axis", "anchor"});
  check_exclusive(n, "scale", "target_size_m");
  const Node file_node = n["mesh"];
  const std::filesystem::path file = file_node.as_path();
  std::error_code ec;
  if (!std::filesystem::is_regular_file(file, ec)) file_node.fail("mesh file not found: " + file.string());
  const std::string up = n.has("up_axis") ? n["up_axis"].as_choice({"x", "y", "z"}) : "z";
  const std::string anchor = n.has("anchor") ? n["anchor"].as_choice({"mesh_origin", "center", "bottom_center"})
                                             : "mesh_origin";
  Eigen::Vector3d scale = Eigen::Vector3d::Ones();
  if (n.has("scale")) {
    scale = vector3_or_scalar(n["scale"]);
    if ((scale.array() <= 0.0).any() || !scale.allFinite()) n["scale"].fail("scale must be > 0");
  }
  const double target = n.has("target_size_m") ? n["target_size_m"].as_double(1e-4, 100.0) : 0.0;
  if (!load) return {};
  auto mesh = load_mesh(file);
  if (!mesh) file_node.fail(mesh.error().message);
  // Up axis first, then scale (target size is the largest extent after it), then the anchor.
  Pose T_up = Pose::Identity();
  T_up.linear() = up_rotation(up);
  TriangleMesh m = mesh->transformed(T_up);
  if (target > 0.0) {
    const double extent = m.bounds().sizes().maxCoeff();
    if (!(extent > 0.0)) file_node.fail("mesh has zero extent: cannot scale to target_size_m");
    scale = Eigen::Vector3d::Constant(target / extent);
  }
  for (auto& v : m.vertices) v = v.cwiseProduct(scale.cast<float>());
  if (anchor != "mesh_origin") {
    const auto b = m.bounds();
    Eigen::Vector3f a = b.center();
    if (anchor == "bottom_center") a.z() = b.min().z();
    for (auto& v : m.vertices) v -= a;
  }
  return m;
}

Body parse_body(const Node& n, BodyKind kind, bool load, const std::string& fallback_name) {
  if (!n.is_map()) n.fail("expected a body (a map)");
  Body body;
  body.kind = kind;
  body.name = n.has("name") ? n["name"].as_string() : fallback_name;
  const Pose T_world_body = n.has("pose") ? n["pose"].as_pose() : Pose::Identity();
  if (n.has("parts")) {
    n.expect_keys({"name", "pose", "parts"});
    const Node parts = n["parts"];
    if (!parts.is_sequence() || parts.size() == 0) parts.fail("expected a non-empty list of shapes");
    for (std::size_t i = 0; i < parts.size(); ++i) {
      const Node p = parts.at(i);
      if (!p.is_map()) p.fail("expected a shape (a map)");
      if (p.has("parts")) p["parts"].fail("parts do not nest");
      const Pose T_body_part = p.has("pose") ? p["pose"].as_pose() : Pose::Identity();
      body.mesh_world.append(parse_shape(p, load).transformed(T_world_body * T_body_part));
    }
  } else {
    body.mesh_world = parse_shape(n, load).transformed(T_world_body);
  }
  return body;
}

// ---- robot and sensor ----------------------------------------------------------------------------

RobotSetup parse_robot(const Node& n) {
  n.expect_keys({"urdf", "builtin", "base_pose", "initial_joints_deg", "sensor_mount"});
  RobotSetup r;
  check_exclusive(n, "urdf", "builtin");
  if (n.has("urdf")) {
    r.urdf = n["urdf"].as_path();
    std::error_code ec;
    if (!std::filesystem::is_regular_file(*r.urdf, ec)) n["urdf"].fail("URDF file not found: " + r.urdf->string());
  } else if (n.has("builtin")) {
    r.builtin = n["builtin"].as_string();
    if (r.builtin.empty()) n["builtin"].fail("empty arm name");
  } else {
    n.fail("needs urdf (a file) or builtin (an arm name)");
  }
  if (n.has("base_pose")) r.T_world_base = n["base_pose"].as_pose();
  if (n.has("initial_joints_deg")) {
    const auto q = n["initial_joints_deg"].as_doubles();
    if (q.size() != 6) n["initial_joints_deg"].fail("expected 6 joint angles");
    for (int i = 0; i < kNumJoints; ++i) r.initial_joints_rad[i] = q[static_cast<std::size_t>(i)] * kDeg;
  }
  if (n.has("sensor_mount")) r.T_flange_sensor = n["sensor_mount"].as_pose();
  return r;
}

SensorSetup parse_sensor(const Node& n) {
  n.expect_keys({"width", "height", "fov_deg", "min_range_m", "max_range_m", "breakdown_angle_deg", "noise"});
  SensorSetup s;
  auto& spec = s.spec;
  if (n.has("width")) spec.width = n["width"].as_int(1, 4096);
  if (n.has("height")) spec.height = n["height"].as_int(1, 4096);
  if (n.has("fov_deg")) spec.fov_rad = n["fov_deg"].as_double(0.1, 179.0) * kDeg;
  if (n.has("min_range_m")) spec.min_range_m = n["min_range_m"].as_double(0.0, 100.0);
  if (n.has("max_range_m")) spec.max_range_m = n["max_range_m"].as_double(1e-3, 1000.0);
  if (n.has("breakdown_angle_deg")) spec.breakdown_angle_rad = n["breakdown_angle_deg"].as_double(0.1, 90.0) * kDeg;
  if (n.has("noise")) {
    const Node z = n["noise"];
    z.expect_keys({"enabled", "seed", "near_m", "near_limit_m", "far_fraction", "clip_sigma"});
    if (z.has("enabled")) s.noise.enabled = z["enabled"].as_bool();
    if (z.has("seed")) s.noise.seed = static_cast<std::uint64_t>(z["seed"].as_int(0, 2147483647));
    if (z.has("near_m")) spec.noise_near_m = z["near_m"].as_double(0.0, 1.0);
    if (z.has("near_limit_m")) spec.noise_near_limit_m = z["near_limit_m"].as_double(0.0, 100.0);
    if (z.has("far_fraction")) spec.noise_far_fraction = z["far_fraction"].as_double(0.0, 1.0);
    if (z.has("clip_sigma")) s.noise.clip_sigma = z["clip_sigma"].as_double(0.0, 100.0);
  }
  if (auto ok = spec.validate(); !ok) n.fail(ok.error().message);
  return s;
}

Scene parse(const Node& root, bool load) {
  root.expect_keys({"name", "description", "workspace", "roi", "object", "obstacles", "supports", "robot", "sensor"});
  Scene scene;
  SceneSetup& s = scene.setup;
  s.file = root.file();
  s.name = root.has("name") ? root["name"].as_string() : root.file().stem().string();
  if (root.has("workspace")) s.workspace = parse_workspace(root["workspace"]);
  s.roi = parse_roi(root["roi"], s.workspace);
  s.robot = parse_robot(root["robot"]);
  if (root.has("sensor")) s.sensor = parse_sensor(root["sensor"]);
  if (!s.workspace.contains(s.robot.T_world_base.translation())) {
    root["robot"].fail("the robot base lies outside the workspace");
  }

  SceneWorld& w = scene.world;
  const Node obj = root["object"];
  w.object = parse_body(obj, BodyKind::kObject, load, "object");
  auto bodies = [&](std::string_view key, BodyKind kind) {
    if (!root.has(key)) return;
    const Node list = root[key];
    if (!list.is_sequence()) list.fail("expected a list of bodies");
    for (std::size_t i = 0; i < list.size(); ++i) {
      w.obstacles.push_back(parse_body(list.at(i), kind, load, fmt::format("{}[{}]", key, i)));
    }
  };
  bodies("supports", BodyKind::kSupport);
  bodies("obstacles", BodyKind::kObstacle);
  if (load) {
    const auto b = w.object.mesh_world.bounds().cast<double>();
    if (!s.workspace.box().contains(b)) obj.fail("the object reaches outside the workspace");
    if (!s.roi.contains(b.center())) obj.fail("the object's centre lies outside the region of interest");
  }
  return scene;
}

}  // namespace

Eigen::Vector3i Workspace::dims() const {
  return (size_m / voxel_m).array().round().cast<int>();
}

bool Workspace::contains(const Eigen::Vector3d& p) const { return box().contains(p); }

bool RegionOfInterest::contains(const Eigen::Vector3d& p) const {
  if (half_extents_m) return ((p - center_m).cwiseAbs().array() <= half_extents_m->array()).all();
  return (p - center_m).norm() <= radius_m;
}

std::vector<const Body*> SceneWorld::environment() const {
  std::vector<const Body*> out;
  for (const auto& b : obstacles) out.push_back(&b);
  return out;
}

geometry::TriangleMesh SceneWorld::merged() const {
  TriangleMesh m = object.mesh_world;
  for (const auto& b : obstacles) m.append(b.mesh_world);
  return m;
}

Scene load_scene(const std::filesystem::path& file) { return parse(Node::load_file(file), true); }

SceneSetup load_scene_setup(const std::filesystem::path& file) {
  return parse(Node::load_file(file), false).setup;
}

Scene parse_scene(std::string_view yaml, const std::filesystem::path& pretend_file) {
  return parse(Node::parse(yaml, pretend_file.string()), true);
}

SceneSetup parse_scene_setup(std::string_view yaml, const std::filesystem::path& pretend_file) {
  return parse(Node::parse(yaml, pretend_file.string()), false).setup;
}

std::filesystem::path resolve_scene_path(std::string_view name_or_path) {
  const std::filesystem::path p(name_or_path);
  std::error_code ec;
  if (std::filesystem::is_regular_file(p, ec)) return p;
  if (p.has_extension() || p.has_parent_path()) return config::resolve(p);
  return config::resolve(std::filesystem::path("config/scenes") / (std::string(name_or_path) + ".yaml"));
}

}  // namespace vantage::scene
