#pragma once
// Loading triangle meshes from files: PLY with our own reader (cloud_io.hpp), STL, OBJ and the other
// formats through assimp.

#include <filesystem>

#include "vantage/core/error.hpp"
#include "vantage/geometry/geometry.hpp"

namespace vantage::scene {

/// All triangles of all meshes in the file, in the file's own units and frame (node transforms
/// applied; assimp's formats with duplicate vertices joined). kNotFound for a missing file, kIoError
/// for one that cannot be read or holds no triangles.
Expected<geometry::TriangleMesh> load_mesh(const std::filesystem::path& path);

}  // namespace vantage::scene
