#pragma once
// What the run report's 3D view draws (the scene, the arm at each scan, the sensor's path, the model
// coloured by the view that first saw it, the unknown space left, the ground truth missed) and the
// reductions that keep the page small: point and mesh decimation, the first-view index.

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "vantage/geometry/geometry.hpp"

namespace vantage::coordinator {

/// Everything in the world frame, metres. Filled by the report tool (vantage_report).
struct View3D {
  struct Mesh {
    std::string name;
    std::string kind;                         ///< "support", "obstacle" (scene bodies) or "link" (the arm)
    geometry::TriangleMesh mesh;              ///< world frame for bodies; the link's own frame for links
  };
  Eigen::Vector3d center_m = Eigen::Vector3d::Zero();  ///< the ROI's centre: where the camera looks
  double radius_m = 0.3;                               ///< the ROI's radius
  std::vector<Mesh> bodies;                   ///< the scene's supports and obstacles
  std::vector<Mesh> links;                    ///< the arm's frames (base, links 1..6, sensor body)
  /// Per iteration: each link's world pose when that iteration's scan was taken (links.size() each).
  std::vector<std::vector<geometry::Pose>> link_poses;
  std::vector<geometry::Pose> scan_poses;     ///< per iteration: T_world_sensor of its scan
  /// Per iteration: the sensor's positions along the motion that followed its scan (empty: none).
  std::vector<std::vector<Eigen::Vector3f>> sensor_path;
  std::vector<Eigen::Vector3f> model_points;  ///< the final model, decimated
  std::vector<std::uint16_t> first_view;      ///< per model point: the 1-based iteration whose model first held it
  std::vector<Eigen::Vector3f> unknown_voxels;  ///< centres of unknown voxels bordering known free space, near the object
  double unknown_voxel_m = 0.01;
  /// Ground truth (simulation, the evaluator's role): scannable surface samples no model point covers.
  std::vector<Eigen::Vector3f> missed_points;
  bool empty() const { return scan_poses.empty() && model_points.empty() && bodies.empty(); }
};

/// One point per cell of an axis-aligned grid of `cell_m` (the first one met); the cell grows by
/// 1.25x until at most `max_points` are left.
std::vector<Eigen::Vector3f> decimate_points(std::span<const Eigen::Vector3f> points, double cell_m,
                                             std::size_t max_points);

/// Vertex clustering: vertices merged per cell of `cell_m`, triangles that collapse dropped. The
/// cell doubles until at most `max_triangles` are left (a mesh already that small is kept as is).
geometry::TriangleMesh decimate_mesh(const geometry::TriangleMesh& mesh, double cell_m, std::size_t max_triangles);

/// For each of `points`, the first view whose cloud has a point in the same cell of `cell_m` or a
/// neighbouring one. Views are added in order; a point no view reached keeps 0.
class FirstSeen {
 public:
  FirstSeen(std::span<const Eigen::Vector3f> points, double cell_m);
  void add_view(std::uint16_t view, std::span<const Eigen::Vector3f> cloud);
  const std::vector<std::uint16_t>& views() const { return views_; }

 private:
  double cell_m_;
  std::vector<std::uint16_t> views_;
  std::vector<std::uint64_t> cell_of_;                 ///< per point: its cell's key
  std::vector<std::pair<std::uint64_t, std::uint32_t>> pending_;  ///< (cell key, point), sorted; unseen points
};

/// An iteration's note in short: a status (the scan "fused" or "not fused"; the motion after it
/// "moved", "explored", "motion rejected" or "stayed") and the note's clauses cut before their
/// details (at " (" unless it holds one word, a code; at ": " when still long), at most `max_chars` long.
struct ShortReason {
  std::string status;
  std::string line;
};
ShortReason short_reason(bool registered, bool exploration, bool moved, const std::string& note,
                         std::size_t max_chars = 140);

/// The 3D view's data as JSON (positions quantised to 0.1 mm about center_m, base64 typed arrays;
/// model points sorted by first view, with the count of each view's): what report.js reads.
std::string view3d_json(const View3D& view);

}  // namespace vantage::coordinator
