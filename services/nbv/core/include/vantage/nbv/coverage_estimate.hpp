#pragma once
// How complete the model looks, from the model and the map alone (never the ground truth): the
// fraction of modelled surface whose surroundings are all known. A model point is "open" when
// some voxel on its outer side (a ring in the tangent plane, lifted along the normal) is still
// unknown: the seen surface continues into unseen space there. A closed, fully seen object has no
// open points; the estimate is the coordinator's termination signal (no growth over N views).

#include <span>

#include <Eigen/Core>

#include "vantage/map/occupancy_map.hpp"

namespace vantage::nbv {

struct CoverageEstimateSettings {
  double ring_radius_m = 0.02;   ///< tangent-plane ring probed around each point, m
  int ring_samples = 8;          ///< probes on the ring
  double lift_m = 0.01;          ///< probes sit this far out along the normal (off the surface's own voxels), m
  double sample_voxel_m = 0.01;  ///< model points thinned to one per voxel of this size, m
};

struct CoverageEstimate {
  std::size_t points = 0;        ///< thinned model points examined
  std::size_t open = 0;          ///< of which border unknown space
  double closed_fraction = 0.0;  ///< 1 - open / points (0 with no points)
};

/// `normals` are unit and point away from the surface towards where it was seen from (zero
/// normals are probed on a sphere instead).
CoverageEstimate estimate_coverage(std::span<const Eigen::Vector3f> points, std::span<const Eigen::Vector3f> normals,
                                   const map::OccupancyMap& map, const CoverageEstimateSettings& settings = {});

}  // namespace vantage::nbv
