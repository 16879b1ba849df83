#pragma once
// Loading triangle meshes from files (PLY, STL, OBJ and the other formats assimp reads).

#include <filesystem>

#include "vantage/core/error.hpp"
#include "vantage/geometry/geometry.hpp"

namespace vantage::scene {

/// All triangles of all meshes in the file, in the file's own units and frame (node transforms
/// applied), duplicate vertices joined. kNotFound for a missing file, kIoError for one assimp
/// cannot read or that holds no triangles.
Expected<geometry::TriangleMesh> load_mesh(const std::filesystem::path& path);

}  // namespace vantage::scene
