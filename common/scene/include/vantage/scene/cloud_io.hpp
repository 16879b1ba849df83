#pragma once
// Point cloud and PLY mesh files without PCL or assimp: PLY (ascii, binary little/big endian) and PCD (ascii,
// binary; not binary_compressed). Only x, y, z (and a PLY's faces) are read; other properties are
// skipped.

#include <filesystem>
#include <span>
#include <vector>

#include <Eigen/Core>

#include "vantage/core/error.hpp"
#include "vantage/geometry/geometry.hpp"

namespace vantage::scene {

/// Reads the vertices of a .ply or the points of a .pcd (by extension, case-insensitive).
/// Non-finite points are dropped. kNotFound, kIoError (malformed, unsupported encoding).
Expected<std::vector<Eigen::Vector3f>> read_cloud(const std::filesystem::path& path);
Expected<std::vector<Eigen::Vector3f>> read_ply(const std::filesystem::path& path);
Expected<std::vector<Eigen::Vector3f>> read_pcd(const std::filesystem::path& path);
/// A PLY mesh: its vertices and its faces' `vertex_indices` (polygons as fans; faces of fewer than
/// three vertices and triangles on non-finite vertices dropped). kIoError for an index out of range
/// or no triangle at all. Our own reader, not assimp's: assimp 5.2.5 misreads some large binary PLY
/// meshes (faces of 0 or 1 index) and then aborts in its triangulation.
Expected<geometry::TriangleMesh> read_ply_mesh(const std::filesystem::path& path);

/// Writes x, y, z as float: binary little endian or ascii.
Expected<void> write_ply(const std::filesystem::path& path, std::span<const Eigen::Vector3f> points,
                         bool binary = true);
Expected<void> write_pcd(const std::filesystem::path& path, std::span<const Eigen::Vector3f> points,
                         bool binary = true);

}  // namespace vantage::scene
