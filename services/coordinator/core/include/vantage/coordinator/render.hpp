#pragma once
// Small software renderer for the run report: shaded pictures of the model mesh or cloud as PNG,
// so the report is one self-contained file with no viewer needed.

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "vantage/geometry/geometry.hpp"

namespace vantage::coordinator {

struct Image {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> rgb;  ///< row-major, 3 bytes a pixel
};

/// Orthographic view of `mesh` looking along `view_dir` (world frame, z up on screen), Lambert
/// shaded with a z-buffer, framed to the mesh's bounds.
Image render_mesh(const geometry::TriangleMesh& mesh, const Eigen::Vector3d& view_dir, int width, int height);
/// The same for a point cloud: each point a small depth-tested splat, shaded by depth.
Image render_points(const std::vector<Eigen::Vector3f>& points, const Eigen::Vector3d& view_dir, int width, int height);

/// PNG encoding (8-bit RGB, zlib).
std::vector<std::uint8_t> encode_png(const Image& image);

}  // namespace vantage::coordinator
