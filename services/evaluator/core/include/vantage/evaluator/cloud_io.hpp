#pragma once
// Minimal point cloud files without PCL: PLY (ascii, binary little/big endian) and PCD (ascii,
// binary; not binary_compressed). Only x, y, z are read; other properties are skipped.

#include <filesystem>
#include <span>
#include <vector>

#include <Eigen/Core>

#include "vantage/core/error.hpp"

namespace vantage::evaluator {

/// Reads the vertices of a .ply or the points of a .pcd (by extension, case-insensitive).
/// Non-finite points are dropped. kNotFound, kIoError (malformed, unsupported encoding).
Expected<std::vector<Eigen::Vector3f>> read_cloud(const std::filesystem::path& path);
Expected<std::vector<Eigen::Vector3f>> read_ply(const std::filesystem::path& path);
Expected<std::vector<Eigen::Vector3f>> read_pcd(const std::filesystem::path& path);

/// Writes x, y, z as float: binary little endian or ascii.
Expected<void> write_ply(const std::filesystem::path& path, std::span<const Eigen::Vector3f> points,
                         bool binary = true);
Expected<void> write_pcd(const std::filesystem::path& path, std::span<const Eigen::Vector3f> points,
                         bool binary = true);

}  // namespace vantage::evaluator
