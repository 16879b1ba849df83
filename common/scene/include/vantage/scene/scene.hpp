#pragma once
// Scene files (config/scenes/*.yaml, format in docs/scenes.md). A scene splits in two:
//   SceneSetup: what the planners may know (robot, sensor, imaging workspace, region of interest);
//   SceneWorld: the ground truth (object and obstacle meshes in the world frame), which only the
//               simulators (sensor_sim, arm_sim) and the evaluator may read.
// Planners load only the setup (load_scene_setup), which never reads a mesh file.

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "vantage/core/joints.hpp"
#include "vantage/geometry/geometry.hpp"
#include "vantage/sensor_model/range_image.hpp"

namespace vantage::scene {

/// The arm that carries the scanner.
struct RobotSetup {
  std::optional<std::filesystem::path> urdf;  ///< absolute URDF path (resolved against the scene file), or
  std::string builtin;                        ///< a built-in arm name (kinematics::ArmModel::builtin)
  geometry::Pose T_world_base = geometry::Pose::Identity();
  Joints initial_joints_rad = Joints::Zero();
  /// Scanner pose on the flange; nullopt: the arm's default mount.
  std::optional<geometry::Pose> T_flange_sensor;
};

/// How the simulator perturbs ranges (the magnitudes are in SensorSpec).
struct NoiseSetup {
  bool enabled = true;
  std::uint64_t seed = 1;
  double clip_sigma = 3.0;  ///< redraw beyond +-clip_sigma sigma (0: unclipped)
};

struct SensorSetup {
  sensor_model::SensorSpec spec;
  NoiseSetup noise;
};

/// The imaging workspace: an axis-aligned box on a voxel grid (paper: 2.56 m cube at 1 cm).
struct Workspace {
  Eigen::Vector3d origin_m{-1.28, -1.28, 0.0};  ///< minimum corner
  Eigen::Vector3d size_m{2.56, 2.56, 2.56};
  double voxel_m = 0.01;

  Eigen::Vector3i dims() const;  ///< voxels per axis (size / voxel, rounded)
  bool contains(const Eigen::Vector3d& p_world) const;
  Eigen::AlignedBox3d box() const { return {origin_m, origin_m + size_m}; }
};

/// Where the object is: a sphere, or a box when half extents are given. Planners aim here.
struct RegionOfInterest {
  Eigen::Vector3d center_m = Eigen::Vector3d::Zero();
  double radius_m = 0.0;                          ///< bounding sphere (always set)
  std::optional<Eigen::Vector3d> half_extents_m;  ///< axis-aligned box, if given
  /// Radii of the NBV's viewing spheres about center_m, when the scene sets them (else the NBV's
  /// own): what suits the object's size and where the arm can go, like the box itself.
  std::vector<double> view_radii_m;
  bool contains(const Eigen::Vector3d& p_world) const;
};

struct SceneSetup {
  std::string name;
  std::filesystem::path file;  ///< the scene file it came from
  RobotSetup robot;
  SensorSetup sensor;
  Workspace workspace;
  RegionOfInterest roi;
};

enum class BodyKind : std::uint8_t { kObject, kObstacle, kSupport };

/// One body of the ground truth, triangulated in the world frame.
struct Body {
  std::string name;
  BodyKind kind = BodyKind::kObstacle;
  geometry::TriangleMesh mesh_world;
};

struct SceneWorld {
  Body object;                   ///< the object to model
  std::vector<Body> obstacles;   ///< obstacles and supports (floor, table, pedestal)

  /// Every body except the object (what an arm may collide with besides the object).
  std::vector<const Body*> environment() const;
  /// All triangles (object included) in one mesh.
  geometry::TriangleMesh merged() const;
};

struct Scene {
  SceneSetup setup;
  SceneWorld world;
};

/// Loads and validates a scene file with its meshes. Throws vantage::ConfigError naming the
/// file, the key and the problem (unknown keys, bad values, missing mesh or URDF files, an object
/// or ROI outside the workspace).
Scene load_scene(const std::filesystem::path& file);
/// Validates the whole file but builds only the setup: no mesh is read (for planners).
SceneSetup load_scene_setup(const std::filesystem::path& file);
/// Same as load_scene, from text (for tests); relative paths resolve against `base_dir`.
Scene parse_scene(std::string_view yaml, const std::filesystem::path& pretend_file);
/// Same as load_scene_setup, from text (tests/fuzz): no mesh is read.
SceneSetup parse_scene_setup(std::string_view yaml, const std::filesystem::path& pretend_file);

/// Scene by name ("bunny") or path: a name resolves to config/scenes/<name>.yaml under the
/// source tree (vantage::config::resolve).
std::filesystem::path resolve_scene_path(std::string_view name_or_path);

}  // namespace vantage::scene
