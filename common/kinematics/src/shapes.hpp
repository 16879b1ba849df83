#pragma once
// Link geometry as triangles: URDF primitives tessellated so that the triangles enclose the exact
// shape (collision checks and sphere covers stay conservative), meshes read with assimp.

#include <filesystem>
#include <string>

#include <Eigen/Core>

#include "vantage/core/error.hpp"
#include "vantage/geometry/geometry.hpp"

namespace vantage::kinematics::detail {

geometry::TriangleMesh box_mesh(const Eigen::Vector3d& half_extents_m);
/// Cylinder along z, centred at the origin, circumscribed by an n-gon prism.
geometry::TriangleMesh cylinder_mesh(double radius_m, double length_m, int sides = 16);
/// A polyhedron enclosing the sphere.
geometry::TriangleMesh sphere_mesh(double radius_m, int segments = 12);
/// Reads any mesh format assimp knows, scaled per axis; all sub-meshes merged.
Expected<geometry::TriangleMesh> load_mesh_file(const std::filesystem::path& file, const Eigen::Vector3d& scale);

}  // namespace vantage::kinematics::detail
