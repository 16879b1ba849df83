#pragma once
// Test support (tests and benchmark only: it reads the ground truth, as only tests may): the
// bunny on a table, scanned by the sensor engineer's simulated URG-04LX from views around it,
// with reported poses perturbed the way the arm's encoder noise and calibration offset do.

#include <cstdint>
#include <random>
#include <vector>

#include "vantage/geometry/geometry.hpp"
#include "vantage/registration/registrar.hpp"
#include "vantage/sensor_model/range_image.hpp"
#include "vantage/sensor_sim/scanner.hpp"

namespace vantage::registration::testing {

struct BunnyWorldSettings {
  double object_size_m = 0.25;           ///< largest extent of the bunny
  Eigen::Vector3d base_center_m{0.0, 0.55, 0.30};  ///< centre of the bunny's footprint (on the table)
  bool table = true;                     ///< a table top under the bunny (outside the ROI)
  bool noise = true;
  std::uint64_t seed = 1;
};

struct View {
  geometry::Pose T_true;      ///< ground truth sensor pose
  geometry::Pose T_reported;  ///< what the arm reports
};

class BunnyWorld {
 public:
  explicit BunnyWorld(const BunnyWorldSettings& settings = {});

  /// ROI enclosing the bunny (a little above the table so the table top stays out).
  Aabb roi() const { return roi_; }
  Eigen::Vector3d center() const { return center_; }
  const geometry::TriangleMesh& object_mesh() const { return object_; }
  /// Uniform samples on the object surface (by area): the evaluator's protocol.
  std::vector<Eigen::Vector3f> ground_truth_samples(int count, std::uint64_t seed) const;

  sensor_model::RangeImage scan(const View& view, std::uint64_t sequence);
  ScanInput scan_input(const View& view, std::uint64_t sequence, const ImageFilterSettings& filter = {});
  const sensor_model::RayTable& rays() const { return scanner_.rays(); }

 private:
  BunnyWorldSettings settings_;
  geometry::TriangleMesh object_;
  Aabb roi_;
  Eigen::Vector3d center_;
  sensor_sim::Scanner scanner_;
};

/// `count` views on a ring at `distance_m` from `center`, `elevation_rad` above it, azimuths
/// starting at `azimuth0_rad` in steps of `step_rad`, all looking at `center`.
std::vector<geometry::Pose> ring_views(const Eigen::Vector3d& center, int count, double distance_m,
                                       double elevation_rad, double azimuth0_rad, double step_rad);

/// A reported pose: the true one with a constant calibration offset (sensor frame) and random
/// encoder-like noise (a few mm and a fraction of a degree).
struct PoseErrorModel {
  geometry::Pose calibration = geometry::Pose::Identity();  ///< T_true * calibration (constant)
  double noise_translation_m = 0.002;    ///< per axis, one sigma
  double noise_rotation_rad = 0.002;     ///< per axis, one sigma (~0.11 degrees)
};
geometry::Pose reported_pose(const geometry::Pose& T_true, const PoseErrorModel& model, std::mt19937_64& rng);

/// Coverage (fraction of `truth` with a point of `model` within `radius_m`), brute force on a grid.
double coverage(const std::vector<Eigen::Vector3f>& truth, const std::vector<Eigen::Vector3f>& model, double radius_m);

}  // namespace vantage::registration::testing
