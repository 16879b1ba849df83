#pragma once
// The discrete 5-D viewpoint space V of the paper (Section III-B): concentric spheres centred on
// the region of interest, each cut into theta x phi position patches, and at every position a
// theta x phi grid of absolute viewing-axis directions. The sensor's conical field of view makes
// the roll about the axis irrelevant, so a viewpoint is (sphere, theta_p, phi_p, theta_o, phi_o).

#include <cstdint>
#include <functional>
#include <vector>

#include <Eigen/Core>

#include "vantage/core/error.hpp"
#include "vantage/geometry/geometry.hpp"

namespace vantage::nbv {

/// Resolution and size of V. Defaults: 4 spheres x 32 x 32 positions x 32 x 32 orientations.
struct ViewpointSpaceSettings {
  std::vector<double> radii_m{0.35, 0.45, 0.55, 0.65};  ///< sphere radii around the ROI centre, m
  int position_theta_cells = 32;     ///< polar cells of a position sphere (theta in [0, pi], from +z)
  int position_phi_cells = 32;       ///< azimuth cells of a position sphere (phi in [0, 2 pi))
  int orientation_theta_cells = 32;  ///< polar cells of the viewing-axis direction
  int orientation_phi_cells = 32;    ///< azimuth cells of the viewing-axis direction

  /// Positive finite radii, 1..4096 cells per axis, fewer than 2^32 viewpoints.
  Expected<void> validate() const;
};

/// The cell coordinates of one viewpoint.
struct ViewpointCell {
  int sphere = 0;
  int pos_theta = 0;
  int pos_phi = 0;
  int ori_theta = 0;
  int ori_phi = 0;
};

/// Cell centres: theta_i = (i + 0.5) pi / n_theta, phi_j = (j + 0.5) 2 pi / n_phi, for positions
/// (on a sphere of radius r around the centre) and orientations (absolute world directions) alike.
/// Linear index: viewpoint = position * orientation_count() + orientation, position =
/// (sphere * n_theta + i) * n_phi + j, orientation = k * n_phi_o + l.
class ViewpointSpace {
 public:
  /// Throws ConfigError on invalid settings or a non-finite centre (a start-up misconfiguration).
  ViewpointSpace(const Eigen::Vector3d& center_m, const ViewpointSpaceSettings& settings);

  const ViewpointSpaceSettings& settings() const { return settings_; }
  const Eigen::Vector3d& center() const { return center_; }
  int sphere_count() const { return static_cast<int>(settings_.radii_m.size()); }
  int n_theta() const { return settings_.position_theta_cells; }
  int n_phi() const { return settings_.position_phi_cells; }
  int n_theta_o() const { return settings_.orientation_theta_cells; }
  int n_phi_o() const { return settings_.orientation_phi_cells; }
  std::uint32_t position_count() const { return static_cast<std::uint32_t>(positions_.size()); }
  std::uint32_t orientation_count() const { return static_cast<std::uint32_t>(axes_.size()); }
  std::uint64_t size() const { return std::uint64_t{position_count()} * orientation_count(); }

  std::uint32_t position_index(int sphere, int i, int j) const {
    return static_cast<std::uint32_t>((sphere * n_theta() + i) * n_phi() + j);
  }
  std::uint32_t orientation_index(int k, int l) const { return static_cast<std::uint32_t>(k * n_phi_o() + l); }
  std::uint32_t index(const ViewpointCell& c) const {
    return position_index(c.sphere, c.pos_theta, c.pos_phi) * orientation_count() +
           orientation_index(c.ori_theta, c.ori_phi);
  }
  ViewpointCell cell(std::uint32_t viewpoint) const;

  double pos_theta(int i) const { return (i + 0.5) * kPi / n_theta(); }
  double pos_phi(int j) const { return (j + 0.5) * 2.0 * kPi / n_phi(); }
  double ori_theta(int k) const { return (k + 0.5) * kPi / n_theta_o(); }
  double ori_phi(int l) const { return (l + 0.5) * 2.0 * kPi / n_phi_o(); }

  /// World position of position cell `position`, m.
  const Eigen::Vector3d& position(std::uint32_t position) const { return positions_[position]; }
  /// Unit viewing axis (sensor z) of orientation cell `orientation`, world frame.
  const Eigen::Vector3d& axis(std::uint32_t orientation) const { return axes_[orientation]; }
  /// Axes as float structure-of-arrays for the vectorised orientation test.
  const std::vector<float>& axis_x() const { return ax_; }
  const std::vector<float>& axis_y() const { return ay_; }
  const std::vector<float>& axis_z() const { return az_; }

  /// Sensor pose of a viewpoint: origin at the position, z along the axis, roll 0 as
  /// geometry::look_along defines it. The roll is free: any rotation about z sees the same.
  geometry::Pose pose(std::uint32_t viewpoint) const;

  /// Positions outside `box` are disabled (never candidates); all are enabled by default.
  void restrict_positions(const Eigen::AlignedBox3d& box);
  /// Further disables the positions whose pose looking at the centre `keep` rejects (e.g. poses
  /// the arm cannot take). Returns the number of positions disabled by it.
  std::uint32_t restrict_positions(const std::function<bool(const geometry::Pose&)>& keep);
  bool position_enabled(std::uint32_t position) const { return enabled_[position] != 0; }
  std::uint32_t enabled_position_count() const;

  static constexpr double kPi = 3.14159265358979323846;

 private:
  Eigen::Vector3d center_;
  ViewpointSpaceSettings settings_;
  std::vector<Eigen::Vector3d> positions_;
  std::vector<Eigen::Vector3d> axes_;
  std::vector<float> ax_, ay_, az_;
  std::vector<std::uint8_t> enabled_;
};

}  // namespace vantage::nbv
