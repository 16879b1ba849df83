#pragma once
// Closed triangle meshes of simple solids, centred at the origin of their own frame, outward
// facing (counter-clockwise seen from outside). Used for scene obstacles, supports and tests.

#include "vantage/geometry/geometry.hpp"

namespace vantage::scene {

/// Axis-aligned box with the given half extents: 12 triangles.
geometry::TriangleMesh make_box(const Eigen::Vector3d& half_extents_m);
/// Cylinder along z, from -height/2 to +height/2, `segments` facets around (>= 3).
geometry::TriangleMesh make_cylinder(double radius_m, double height_m, int segments = 32);
/// Sphere from a subdivided icosahedron: 20 * 4^subdivisions triangles.
geometry::TriangleMesh make_sphere(double radius_m, int subdivisions = 3);
/// A square in the z = 0 plane, side `size_m`, facing +z, split into `cells` x `cells` quads
/// (2 triangles each).
geometry::TriangleMesh make_grid(double size_m, int cells = 1);
/// Each triangle split into 4 (midpoints), `levels` times: a mesh 4^levels times larger with
/// the same surface (for benchmarks that need many triangles).
geometry::TriangleMesh subdivide(const geometry::TriangleMesh& mesh, int levels);

}  // namespace vantage::scene
