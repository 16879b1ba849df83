#pragma once
// Model output: the point cloud (PLY, PCD) and a triangle mesh (Poisson, trimmed to where the
// surface was observed, or greedy projection), written at the end of a run and on request.
// PCL does the reconstruction and the parsing, inside the library only.

#include <cstdint>
#include <filesystem>
#include <span>
#include <vector>

#include "vantage/core/error.hpp"
#include "vantage/geometry/geometry.hpp"
#include "vantage/registration/object_model.hpp"

namespace vantage::registration {

enum class MeshMethod : std::uint8_t {
  kPoisson = 0,           ///< watertight implicit surface, then trimmed to the observed surface
  kGreedyProjection = 1,  ///< PCL GP3: interpolates the points, leaves holes where data is sparse
};

struct MeshSettings {
  MeshMethod method = MeshMethod::kPoisson;
  int poisson_depth = 8;                 ///< octree depth (cells ~ object size / 2^depth)
  double poisson_samples_per_node = 3.0; ///< more smooths noise
  /// Poisson triangles farther than this from every model point are removed: closes the surface
  /// where it was covered and leaves unseen parts open rather than inventing them. 0: keep all.
  double trim_distance_m = 0.006;
  double gp3_search_radius_m = 0.012;    ///< greedy projection: largest edge
  double gp3_mu = 2.5;                   ///< greedy projection: neighbour distance multiplier
  int gp3_max_neighbours = 60;
  std::uint32_t min_observations = 1;    ///< model points seen fewer times are left out
};

/// Points with at least `min_observations`, with normals and counts.
Expected<void> save_cloud_ply(const std::filesystem::path& file, std::span<const ModelPoint> points,
                              std::uint32_t min_observations = 1);
Expected<void> save_cloud_pcd(const std::filesystem::path& file, std::span<const ModelPoint> points,
                              std::uint32_t min_observations = 1);
/// Parses a cloud written above (PLY or PCD by extension) with PCL's readers.
Expected<std::vector<ModelPoint>> load_cloud(const std::filesystem::path& file);

Expected<geometry::TriangleMesh> build_mesh(std::span<const ModelPoint> points, const MeshSettings& settings);
/// Binary little-endian PLY, or binary STL, by extension (.ply / .stl).
Expected<void> save_mesh(const std::filesystem::path& file, const geometry::TriangleMesh& mesh);
/// Parses a mesh: PLY with PCL's reader, STL with a strict binary reader.
Expected<geometry::TriangleMesh> load_mesh(const std::filesystem::path& file);

}  // namespace vantage::registration
