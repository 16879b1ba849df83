#pragma once
// Private: the PCL-backed PLY mesh reader, called from the PCL-free mesh file code.
#include <filesystem>

#include "vantage/core/error.hpp"
#include "vantage/geometry/geometry.hpp"

namespace vantage::registration {
Expected<geometry::TriangleMesh> load_mesh_ply_pcl(const std::filesystem::path& file);
}
