#include "vantage/nbv/viewpoint_space.hpp"

#include <cmath>
#include <string>

namespace vantage::nbv {

Expected<void> ViewpointSpaceSettings::validate() const {
  if (radii_m.empty()) return fail(ErrorCode::kInvalidArgument, "viewpoint space: no sphere radii");
  for (double r : radii_m) {
    if (!std::isfinite(r) || r <= 0.0)
      return fail(ErrorCode::kInvalidArgument, "viewpoint space: radius " + std::to_string(r) + " is not positive");
  }
  for (int n : {position_theta_cells, position_phi_cells, orientation_theta_cells, orientation_phi_cells}) {
    if (n < 1 || n > 4096)
      return fail(ErrorCode::kInvalidArgument, "viewpoint space: cell count " + std::to_string(n) + " not in 1..4096");
  }
  if (orientation_theta_cells * orientation_phi_cells > 65535)
    return fail(ErrorCode::kInvalidArgument, "viewpoint space: more than 65535 orientations per position");
  const double total = static_cast<double>(radii_m.size()) * position_theta_cells * position_phi_cells *
                       orientation_theta_cells * orientation_phi_cells;
  if (total >= 4294967295.0) return fail(ErrorCode::kInvalidArgument, "viewpoint space: 2^32 viewpoints or more");
  return {};
}

ViewpointSpace::ViewpointSpace(const Eigen::Vector3d& center_m, const ViewpointSpaceSettings& settings)
    : center_(center_m), settings_(settings) {
  if (auto ok = settings_.validate(); !ok) throw ConfigError(ok.error().message);
  if (!center_.allFinite()) throw ConfigError("viewpoint space: non-finite centre");
  positions_.reserve(static_cast<std::size_t>(sphere_count()) * n_theta() * n_phi());
  for (int s = 0; s < sphere_count(); ++s) {
    for (int i = 0; i < n_theta(); ++i) {
      for (int j = 0; j < n_phi(); ++j) {
        const double t = pos_theta(i), p = pos_phi(j);
        positions_.push_back(center_ + settings_.radii_m[static_cast<std::size_t>(s)] *
                                           Eigen::Vector3d(std::sin(t) * std::cos(p), std::sin(t) * std::sin(p), std::cos(t)));
      }
    }
  }
  for (int k = 0; k < n_theta_o(); ++k) {
    for (int l = 0; l < n_phi_o(); ++l) {
      const double t = ori_theta(k), p = ori_phi(l);
      axes_.emplace_back(std::sin(t) * std::cos(p), std::sin(t) * std::sin(p), std::cos(t));
      ax_.push_back(static_cast<float>(axes_.back().x()));
      ay_.push_back(static_cast<float>(axes_.back().y()));
      az_.push_back(static_cast<float>(axes_.back().z()));
    }
  }
  enabled_.assign(positions_.size(), 1);
}

ViewpointCell ViewpointSpace::cell(std::uint32_t viewpoint) const {
  const std::uint32_t no = orientation_count();
  const std::uint32_t pos = viewpoint / no, ori = viewpoint % no;
  ViewpointCell c;
  c.ori_theta = static_cast<int>(ori / static_cast<std::uint32_t>(n_phi_o()));
  c.ori_phi = static_cast<int>(ori % static_cast<std::uint32_t>(n_phi_o()));
  c.pos_phi = static_cast<int>(pos % static_cast<std::uint32_t>(n_phi()));
  const std::uint32_t st = pos / static_cast<std::uint32_t>(n_phi());
  c.pos_theta = static_cast<int>(st % static_cast<std::uint32_t>(n_theta()));
  c.sphere = static_cast<int>(st / static_cast<std::uint32_t>(n_theta()));
  return c;
}

geometry::Pose ViewpointSpace::pose(std::uint32_t viewpoint) const {
  const std::uint32_t no = orientation_count();
  return geometry::look_along(positions_[viewpoint / no], axes_[viewpoint % no], 0.0);
}

void ViewpointSpace::restrict_positions(const Eigen::AlignedBox3d& box) {
  for (std::size_t p = 0; p < positions_.size(); ++p) enabled_[p] = box.contains(positions_[p]) ? 1 : 0;
}

std::uint32_t ViewpointSpace::restrict_positions(const std::function<bool(const geometry::Pose&)>& keep) {
  std::uint32_t disabled = 0;
  for (std::size_t p = 0; p < positions_.size(); ++p) {
    if (!enabled_[p]) continue;
    if (!keep(geometry::look_along(positions_[p], center_ - positions_[p], 0.0))) {
      enabled_[p] = 0;
      ++disabled;
    }
  }
  return disabled;
}

std::uint32_t ViewpointSpace::enabled_position_count() const {
  std::uint32_t n = 0;
  for (auto e : enabled_) n += e;
  return n;
}

}  // namespace vantage::nbv
