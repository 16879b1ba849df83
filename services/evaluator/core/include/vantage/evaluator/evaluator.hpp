#pragma once
// Ground-truth model quality (simulation only: reads SceneWorld, which planners never may).
// The protocol of docs/figures.md: 10,000 points sampled by area on the object mesh; coverage =
// fraction with a model point within 5 mm; accuracy = model-to-surface distance (mean, 95th
// percentile); and the coverage of the *scannable* part: the ground-truth points some sensor pose
// around the ROI (optionally only those the arm can reach) could see at all.

#include <cstdint>
#include <functional>
#include <memory>
#include <span>
#include <vector>

#include <Eigen/Core>

#include "vantage/core/error.hpp"
#include "vantage/geometry/geometry.hpp"
#include "vantage/scene/scene.hpp"
#include "vantage/sensor_model/range_image.hpp"

namespace vantage::evaluator {

/// Points on a mesh surface, uniform by area, with the normal of the triangle each lies on.
struct SurfaceSamples {
  std::vector<Eigen::Vector3f> points;
  std::vector<Eigen::Vector3f> normals;  ///< unit; orientation follows the triangle's winding
};

/// `count` points uniform by area over `mesh` (deterministic for a given seed). Degenerate
/// triangles get no samples; an empty or zero-area mesh gives none.
SurfaceSamples sample_surface(const geometry::TriangleMesh& mesh, int count = 10000, std::uint64_t seed = 1);

/// For each point, 1 when the vertical line up from it meets `mesh`: a sensor there is beneath the
/// object (the paper's Figure 4: a scan from under the chair's seat). Fails when the ray caster
/// refuses the mesh (a non-finite vertex, an index out of range, an Embree error).
Expected<std::vector<std::uint8_t>> beneath(const geometry::TriangleMesh& mesh,
                                            std::span<const Eigen::Vector3d> points_world);

/// For each ground-truth point: 1 when some cloud point lies within `radius_m` (kd-tree).
std::vector<std::uint8_t> covered_mask(std::span<const Eigen::Vector3f> ground_truth,
                                       std::span<const Eigen::Vector3f> cloud, double radius_m = 0.005);

/// Exact point-to-triangle distance to a mesh (BVH point queries).
class SurfaceDistance {
 public:
  explicit SurfaceDistance(const geometry::TriangleMesh& mesh);
  ~SurfaceDistance();
  SurfaceDistance(SurfaceDistance&&) noexcept;
  SurfaceDistance& operator=(SurfaceDistance&&) noexcept;
  /// Distance from `p` to the nearest point of the mesh (+inf for an empty mesh).
  double distance(const Eigen::Vector3f& p) const;
  /// The nearest point of the mesh to `p` (`p` itself for an empty mesh).
  Eigen::Vector3f closest(const Eigen::Vector3f& p) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

struct Accuracy {
  std::size_t count = 0;   ///< cloud points measured
  double mean_m = 0.0;     ///< mean model-to-surface distance
  double p95_m = 0.0;      ///< 95th percentile
  double max_m = 0.0;
  double far_fraction = 0.0;  ///< of the points, those more than 5 mm (the coverage distance) from the surface
};
Accuracy accuracy(const SurfaceDistance& surface, std::span<const Eigen::Vector3f> cloud);

/// The model lives in the robot's measured frame: an error of the arm's calibration (the
/// encoders' offsets at the first scan, to which the model is anchored) moves it as a whole. The
/// protocol measures accuracy after registering the model to the object; this is that
/// registration: point-to-surface ICP (nearest surface points, Umeyama), trimmed at inlier_m.
struct AlignSettings {
  std::size_t max_points = 4000;  ///< cloud points used (evenly strided)
  int max_iterations = 50;
  double inlier_m = 0.02;         ///< pairs farther apart are left out
  double tolerance_m = 1e-6;      ///< stop when an iteration moves the cloud less than this
};
struct Alignment {
  geometry::Pose T_truth_model = geometry::Pose::Identity();  ///< applied to the model
  double translation_m = 0.0;     ///< how far the model was off
  double rotation_rad = 0.0;
  int iterations = 0;
  std::size_t inliers = 0;        ///< pairs in the last iteration
};
Alignment align_to_surface(const SurfaceDistance& surface, std::span<const Eigen::Vector3f> cloud,
                           const AlignSettings& settings = {});

/// Is the arm able to put the sensor at this pose (IK within limits, no self collision, ...)?
/// Called once per candidate viewpoint, from one thread.
using ReachabilityFn = std::function<bool(const geometry::Pose& T_world_sensor)>;

/// The dense viewpoint set of the scannable mask: positions on concentric spheres about the ROI
/// centre, each looking at the ROI centre and at points offset from it.
struct ScannableSettings {
  std::vector<double> standoffs_m = {0.15, 0.3, 0.5, 0.8, 1.2};  ///< sphere radius minus ROI radius
  int directions_per_sphere = 400;   ///< Fibonacci-sphere positions per radius
  double gaze_offset_fraction = 0.5; ///< besides the centre, gaze at centre +- this * ROI radius on x, y, z
  double surface_margin_m = 0.002;   ///< line of sight stops this short of the point
  /// false: a point is seen only from the side its normal points to (meshes wound consistently
  /// outwards, so a point is never "seen" through its own thin body); true: from either side
  /// (meshes with inconsistent winding).
  bool two_sided = false;
};

struct ScannableResult {
  std::vector<std::uint8_t> mask;    ///< per ground-truth point: seen from some viewpoint
  int viewpoints_total = 0;          ///< candidate poses
  int viewpoints_free = 0;           ///< inside the workspace, outside every body
  int viewpoints_reachable = 0;      ///< ... and accepted by the reachability callback
};

/// Ground-truth points that some viewpoint of the set could see: within [min, max] range, inside
/// the cone, incidence within the breakdown angle, unoccluded by any body of `world`. Fails when
/// the ray caster refuses one of the world's meshes (the message names which).
Expected<ScannableResult> scannable_mask(const SurfaceSamples& ground_truth, const scene::SceneWorld& world,
                                         const scene::SceneSetup& setup, const ScannableSettings& settings = {},
                                         const ReachabilityFn& reachable = nullptr);

struct EvaluatorSettings {
  int samples = 10000;           ///< ground-truth points
  std::uint64_t seed = 1;        ///< sampling seed
  double coverage_radius_m = 0.005;
  bool compute_scannable = true;
  ScannableSettings scannable;
};

struct Report {
  std::size_t cloud_points = 0;
  int ground_truth_points = 0;
  double coverage = 0.0;             ///< covered / all ground-truth points
  int scannable_points = 0;
  double scannable_fraction = 0.0;   ///< scannable / all
  double scannable_coverage = 0.0;   ///< covered and scannable / scannable
  /// The scannable surface that faces down (normal z < -0.7; all such samples without the
  /// scannable mask): what only a view from below sees, e.g. a chair seat's underside.
  int underside_points = 0;
  double underside_coverage = 0.0;   ///< covered / underside_points
  Accuracy accuracy;
  std::vector<std::uint8_t> covered; ///< per ground-truth point: a cloud point within the radius
};

/// Samples the ground truth once, then scores any number of clouds.
class Evaluator {
 public:
  /// Fails when the scannable surface cannot be computed: a mesh of the scene the ray caster
  /// refuses (scannable_mask's error, which names the mesh).
  static Expected<Evaluator> create(const scene::Scene& scene, const EvaluatorSettings& settings = {},
                                    const ReachabilityFn& reachable = nullptr);
  ~Evaluator();
  Evaluator(Evaluator&&) noexcept;
  Evaluator& operator=(Evaluator&&) noexcept;

  const SurfaceSamples& ground_truth() const { return samples_; }
  const std::vector<std::uint8_t>& scannable() const { return scannable_.mask; }
  const ScannableResult& scannable_result() const { return scannable_; }
  Report evaluate(std::span<const Eigen::Vector3f> cloud) const;
  /// The same after registering the cloud to the object (align_to_surface).
  std::pair<Alignment, Report> evaluate_registered(std::span<const Eigen::Vector3f> cloud) const;

 private:
  /// The ground truth sampled, its normals outwards; the scannable mask is create()'s.
  Evaluator(const scene::Scene& scene, const EvaluatorSettings& settings);

  EvaluatorSettings settings_;
  SurfaceSamples samples_;
  ScannableResult scannable_;
  SurfaceDistance surface_;
};

}  // namespace vantage::evaluator
