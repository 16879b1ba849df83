#pragma once
// The registration service's logic without DDS: each scan is registered against the object model
// (seeded with the arm's reported sensor pose), checked, and fused at the corrected pose. A scan
// that fails a check is never fused at the pose ICP produced: it is fused at its reported pose and
// flagged, held back for a retry once the model has grown, or discarded, as configured.

#include <cstdint>
#include <deque>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "vantage/kinematics/collision_model.hpp"
#include "vantage/registration/icp.hpp"
#include "vantage/registration/object_model.hpp"

namespace vantage::sensor_model {
struct RangeImage;
class RayTable;
}  // namespace vantage::sensor_model

namespace vantage::registration {

/// Outcome of one scan. Not an IDL enum: the node's convert (to_msg_status, with FailureReason)
/// maps it onto RegisteredScan.status, many values to one, and writes its name into the reason.
enum class ScanStatus : std::uint8_t {
  kModelInitialised = 0,  ///< first scan: defines the model at its reported pose
  kRegistered = 1,        ///< registered, checks passed, fused at the corrected pose
  kFusedAtReported = 2,   ///< registration refused; fused at the reported pose (flagged)
  kHeldBack = 3,          ///< registration refused; kept for a retry, not fused
  kDiscarded = 4,         ///< refused and not fused (policy, invalid input, or held-back overflow)
};

/// Why a registration was refused. Not an IDL enum: it picks RegisteredScan.status in the node's
/// convert (to_msg_status) and crosses by name in the reason string.
enum class FailureReason : std::uint8_t {
  kNone = 0,
  kInvalidInput = 1,         ///< non-finite pose or points
  kTooFewPoints = 2,         ///< fewer than min_points inside the ROI
  kLowOverlap = 3,           ///< inlier fraction below min_overlap
  kDegenerate = 4,           ///< a direction of motion the surface does not constrain (a plane)
  kHighRmse = 5,             ///< inlier RMSE above max_rmse_m
  kCorrectionTooLarge = 6,   ///< corrected pose too far from the reported one
};

enum class FailurePolicy : std::uint8_t {
  kFuseAtReported = 0,  ///< fuse at the reported pose and flag the scan
  kHoldBack = 1,        ///< keep the scan; retry after each successful fusion
  kDiscard = 2,         ///< drop the scan
};

std::string_view to_string(ScanStatus status);
std::string_view to_string(FailureReason reason);
std::string_view to_string(FailurePolicy policy);

struct RegistrarSettings {
  ModelSettings model;                 ///< the object model (ROI, voxel size, normals)
  IcpSettings icp;                     ///< the aligner
  double source_voxel_m = 0.003;       ///< scan downsampling for ICP (0: use every point)
  /// Scan points kept for ICP up to this far outside the ROI. Keep it below the gap between the ROI
  /// and any support surface (a table top inside the margin biases the alignment).
  double roi_margin_m = 0.0;
  std::size_t min_points = 200;        ///< fewer scan points in the ROI: refused (also a first scan)
  double min_overlap = 0.3;            ///< smallest accepted inlier fraction
  double min_degeneracy_ratio = 0.01;  ///< smallest accepted Hessian eigenvalue ratio
  /// A degenerate scan (planes: a chair's seat and back) is registered in the directions its
  /// surface constrains and keeps the reported pose in the others (IcpSettings::
  /// constrain_below_ratio = min_degeneracy_ratio), instead of being refused.
  bool hold_degenerate_directions = true;
  double max_rmse_m = 0.008;           ///< largest accepted inlier RMSE (point-to-plane)
  double max_correction_m = 0.03;      ///< largest accepted translation of the sensor origin
  double max_correction_rad = 0.05;    ///< largest accepted rotation (~2.9 degrees)
  FailurePolicy on_failure = FailurePolicy::kHoldBack;
  std::size_t max_held_back = 8;       ///< oldest held-back scan is discarded beyond this
  /// A scan held back for low overlap and still refused so after this many further scans is fused
  /// at its reported pose and flagged (kFusedAtReported); 0: never. The arm knows that pose to a
  /// few millimetres, and a model that stops growing is the worse error: a figure-on-a-table run
  /// held back or discarded 103 of its 104 scans and ended with a quarter of the object while its
  /// estimate said 95 %. Low overlap only: it is an absence of evidence (the scan sees surface the
  /// model does not hold yet), while a correction too large or a high RMSE is evidence against
  /// the reported pose (a bunny scan that fitted at 0.44 mm RMSE after an 8 mm / 5.1 deg
  /// correction, fused at its reported pose, put the model's p95 error at 17.5 mm).
  std::size_t fuse_held_after_scans = 3;

  Expected<void> validate() const;
};

/// One scan as registration receives it: points in the sensor frame and the pose as reported.
struct ScanInput {
  std::uint64_t sequence = 0;
  double stamp_s = 0.0;
  Eigen::Isometry3d T_world_sensor_reported = Eigen::Isometry3d::Identity();
  std::vector<Eigen::Vector3f> points_sensor;
};

/// Range-image denoising before anything else sees the scan: the mean range over a window of
/// pixels on the same surface. The URG-04LX's range noise (sigma ~3 mm) otherwise dominates the
/// registration error: a 5x5 window (a local plane fit) cuts it about
/// four-fold, at a bias of ~0.1 mm on curved parts.
struct ImageFilterSettings {
  int half_window = 3;             ///< window of (2k+1)^2 pixels; 0 disables the filter
  double max_range_step_m = 0.015; ///< neighbours farther in range belong to another surface
  double min_valid_fraction = 0.5; ///< fewer same-surface neighbours: the pixel (an edge) is dropped
};

/// The finite returns of a range image in the sensor frame, with its pose and sequence, after
/// the filter.
ScanInput scan_from_image(const sensor_model::RangeImage& image, const sensor_model::RayTable& rays,
                          const ImageFilterSettings& filter = {});

/// Drops the scan's points that lie inside any of `robot` (world frame, at the reported pose): the
/// scanner also sees the robot's own links when a view looks past the arm, and inside the ROI they
/// were fused as object (a bunny run's model had 461 such points, 3 cm and more off the object).
/// Returns how many were dropped.
std::size_t drop_robot_points(ScanInput& scan, std::span<const kinematics::Sphere> robot);

struct ScanResult {
  std::uint64_t sequence = 0;
  double stamp_s = 0.0;
  ScanStatus status = ScanStatus::kDiscarded;
  FailureReason reason = FailureReason::kNone;
  std::string reason_text;              ///< human-readable, with the measured figure and the bound
  bool retried = false;                 ///< a held-back scan processed again
  Eigen::Isometry3d T_world_sensor = Eigen::Isometry3d::Identity();           ///< corrected (or reported)
  Eigen::Isometry3d T_world_sensor_reported = Eigen::Isometry3d::Identity();  ///< as the arm reported
  double rmse_m = 0.0;                  ///< ICP fitness
  double overlap = 0.0;                 ///< ICP inlier fraction
  double degeneracy_ratio = 0.0;
  int held_directions = 0;              ///< directions kept at the reported pose (hold_degenerate_directions)
  double correction_m = 0.0;            ///< |t_corrected - t_reported|
  double correction_rad = 0.0;          ///< angle between corrected and reported rotations
  int iterations = 0;
  std::size_t points_in_roi = 0;
  std::size_t points_fused = 0;
  std::uint64_t model_version = 0;      ///< model version after this scan
  double register_s = 0.0;              ///< wall time of preparation + ICP
  double fuse_s = 0.0;                  ///< wall time of fusion (incl. normals and index)
};

struct ProcessOutcome {
  ScanResult scan;                   ///< the scan just given
  std::vector<ScanResult> retried;   ///< held-back scans that were processed again (fused or dropped)
  std::vector<ModelUpdate> updates;  ///< every model update this call made, in version order
};

class Registrar {
 public:
  explicit Registrar(const RegistrarSettings& settings);

  ProcessOutcome process(const ScanInput& scan);

  const RegistrarSettings& settings() const { return settings_; }
  const ObjectModel& model() const { return model_; }
  /// Replaces the model (a checkpoint reloaded at start).
  void restore(ObjectModel model) { model_ = std::move(model); }
  std::size_t held_back() const { return held_.size(); }

 private:
  struct Prepared;
  Prepared prepare(const ScanInput& scan) const;
  struct Held {
    ScanInput scan;
    std::size_t waited = 0;  ///< scans processed since it was held back
    FailureReason reason = FailureReason::kNone;  ///< of its latest refusal
  };
  ScanResult attempt(const ScanInput& scan, bool retry, FailurePolicy on_failure, std::vector<ModelUpdate>& updates,
                     bool& fused);
  void retry_held(bool fused, ProcessOutcome& out);
  void fuse(const Prepared& prep, const Eigen::Isometry3d& T_world_sensor, ScanResult& result,
            std::vector<ModelUpdate>& updates);

  RegistrarSettings settings_;
  ObjectModel model_;
  std::deque<Held> held_;
};

}  // namespace vantage::registration
