// PCL translation unit 1 of 2: cloud files and surface reconstruction.
#include <algorithm>
#include <cmath>

#include <pcl/PolygonMesh.h>
#include <pcl/conversions.h>
#include <pcl/io/pcd_io.h>
#include <pcl/io/ply_io.h>
#include <pcl/point_types.h>
#include <pcl/search/kdtree.h>
#include <pcl/surface/gp3.h>
#include <pcl/surface/poisson.h>

#include "kd_index.hpp"
#include "mesh_bridge.hpp"
#include "vantage/core/path.hpp"
#include "vantage/registration/surface_output.hpp"

namespace vantage::registration {

namespace {

using Cloud = pcl::PointCloud<pcl::PointNormal>;

Cloud::Ptr to_pcl(std::span<const ModelPoint> points, std::uint32_t min_observations, bool need_normal) {
  auto cloud = std::make_shared<Cloud>();
  cloud->reserve(points.size());
  for (const auto& p : points) {
    if (p.observations < min_observations) continue;
    if (need_normal && p.normal.squaredNorm() < 0.5f) continue;
    pcl::PointNormal q;
    q.x = p.position_m.x();
    q.y = p.position_m.y();
    q.z = p.position_m.z();
    q.normal_x = p.normal.x();
    q.normal_y = p.normal.y();
    q.normal_z = p.normal.z();
    q.curvature = static_cast<float>(p.observations);  // carried in a standard field for the file
    cloud->push_back(q);
  }
  cloud->width = static_cast<std::uint32_t>(cloud->size());
  cloud->height = 1;
  cloud->is_dense = true;
  return cloud;
}

geometry::TriangleMesh from_pcl(const pcl::PolygonMesh& pm) {
  pcl::PointCloud<pcl::PointXYZ> verts;
  pcl::fromPCLPointCloud2(pm.cloud, verts);
  geometry::TriangleMesh mesh;
  mesh.vertices.reserve(verts.size());
  for (const auto& v : verts) mesh.vertices.emplace_back(v.x, v.y, v.z);
  mesh.triangles.reserve(pm.polygons.size());
  const auto nv = static_cast<pcl::index_t>(verts.size());
  for (const auto& poly : pm.polygons) {
    if (poly.vertices.size() != 3) continue;
    if (poly.vertices[0] < 0 || poly.vertices[1] < 0 || poly.vertices[2] < 0 || poly.vertices[0] >= nv ||
        poly.vertices[1] >= nv || poly.vertices[2] >= nv)
      continue;
    mesh.triangles.emplace_back(static_cast<int>(poly.vertices[0]), static_cast<int>(poly.vertices[1]),
                                static_cast<int>(poly.vertices[2]));
  }
  return mesh;
}

// Keeps triangles whose three vertices lie within `max_distance_m` of a model point; drops
// vertices no triangle uses.
geometry::TriangleMesh trim(const geometry::TriangleMesh& mesh, std::span<const ModelPoint> points,
                            double max_distance_m) {
  KdCloud cloud;
  cloud.points.reserve(points.size());
  for (const auto& p : points) cloud.points.push_back(p.position_m);
  KdTree tree(3, cloud, nanoflann::KDTreeSingleIndexAdaptorParams(16));
  const float max_sq = static_cast<float>(max_distance_m * max_distance_m);
  std::vector<std::uint8_t> near(mesh.vertices.size(), 0);
  const int nv = static_cast<int>(mesh.vertices.size());
#pragma omp parallel for schedule(static)
  for (int i = 0; i < nv; ++i) {
    std::uint32_t idx = 0;
    float d = 0.0f;
    tree.knnSearch(mesh.vertices[static_cast<std::size_t>(i)].data(), 1, &idx, &d);
    near[static_cast<std::size_t>(i)] = d <= max_sq ? 1 : 0;
  }
  geometry::TriangleMesh out;
  std::vector<int> remap(mesh.vertices.size(), -1);
  for (const auto& t : mesh.triangles) {
    if (!near[static_cast<std::size_t>(t.x())] || !near[static_cast<std::size_t>(t.y())] ||
        !near[static_cast<std::size_t>(t.z())])
      continue;
    Eigen::Vector3i nt;
    for (int k = 0; k < 3; ++k) {
      int& m = remap[static_cast<std::size_t>(t(k))];
      if (m < 0) {
        m = static_cast<int>(out.vertices.size());
        out.vertices.push_back(mesh.vertices[static_cast<std::size_t>(t(k))]);
      }
      nt(k) = m;
    }
    out.triangles.push_back(nt);
  }
  return out;
}

}  // namespace

Expected<void> save_cloud_ply(const std::filesystem::path& file, std::span<const ModelPoint> points,
                              std::uint32_t min_observations) {
  const auto cloud = to_pcl(points, min_observations, false);
  if (cloud->empty()) return fail(ErrorCode::kInvalidArgument, "no points to write to " + file.string());
  if (pcl::io::savePLYFileBinary(file.string(), *cloud) != 0) return fail(ErrorCode::kIoError, "cannot write " + file.string());
  return {};
}

Expected<void> save_cloud_pcd(const std::filesystem::path& file, std::span<const ModelPoint> points,
                              std::uint32_t min_observations) {
  const auto cloud = to_pcl(points, min_observations, false);
  if (cloud->empty()) return fail(ErrorCode::kInvalidArgument, "no points to write to " + file.string());
  if (pcl::io::savePCDFileBinary(file.string(), *cloud) != 0) return fail(ErrorCode::kIoError, "cannot write " + file.string());
  return {};
}

Expected<std::vector<ModelPoint>> load_cloud(const std::filesystem::path& file) {
  Cloud cloud;
  const std::string ext = lower_extension(file);
  int rc = -1;
  if (ext == ".ply") rc = pcl::io::loadPLYFile(file.string(), cloud);
  else if (ext == ".pcd") rc = pcl::io::loadPCDFile(file.string(), cloud);
  else return fail(ErrorCode::kInvalidArgument, file.string() + ": extension must be .ply or .pcd");
  if (rc < 0) return fail(ErrorCode::kIoError, "cannot parse " + file.string());
  std::vector<ModelPoint> out;
  out.reserve(cloud.size());
  for (const auto& q : cloud) {
    ModelPoint p;
    p.position_m = {q.x, q.y, q.z};
    p.normal = {q.normal_x, q.normal_y, q.normal_z};
    p.observations = static_cast<std::uint32_t>(std::max(0.0f, q.curvature));
    p.id = static_cast<std::uint32_t>(out.size());
    out.push_back(p);
  }
  return out;
}

Expected<geometry::TriangleMesh> build_mesh(std::span<const ModelPoint> points, const MeshSettings& s) {
  const auto cloud = to_pcl(points, s.min_observations, /*need_normal=*/true);
  if (cloud->size() < 10) return fail(ErrorCode::kFailed, "fewer than 10 model points with normals");
  pcl::PolygonMesh pm;
  if (s.method == MeshMethod::kPoisson) {
    if (s.poisson_depth < 4 || s.poisson_depth > 12) return fail(ErrorCode::kInvalidArgument, "poisson_depth must be in [4, 12]");
    pcl::Poisson<pcl::PointNormal> poisson;
    poisson.setDepth(s.poisson_depth);
    poisson.setSamplesPerNode(static_cast<float>(s.poisson_samples_per_node));
    poisson.setManifold(true);
    poisson.setThreads(0);  // all cores (it runs at shutdown, when the pipeline is idle): 3.0 -> 2.5 s for the chair's model
    poisson.setInputCloud(cloud);
    poisson.reconstruct(pm);
  } else {
    auto tree = std::make_shared<pcl::search::KdTree<pcl::PointNormal>>();
    tree->setInputCloud(cloud);
    pcl::GreedyProjectionTriangulation<pcl::PointNormal> gp3;
    gp3.setSearchRadius(s.gp3_search_radius_m);
    gp3.setMu(s.gp3_mu);
    gp3.setMaximumNearestNeighbors(s.gp3_max_neighbours);
    gp3.setMaximumSurfaceAngle(M_PI / 4);
    gp3.setMinimumAngle(M_PI / 18);
    gp3.setMaximumAngle(2 * M_PI / 3);
    gp3.setNormalConsistency(true);
    gp3.setInputCloud(cloud);
    gp3.setSearchMethod(tree);
    gp3.reconstruct(pm);
  }
  geometry::TriangleMesh mesh = from_pcl(pm);
  if (s.method == MeshMethod::kPoisson && s.trim_distance_m > 0.0) mesh = trim(mesh, points, s.trim_distance_m);
  if (mesh.empty()) return fail(ErrorCode::kFailed, "surface reconstruction produced no triangles");
  return mesh;
}

Expected<geometry::TriangleMesh> load_mesh_ply_pcl(const std::filesystem::path& file) {
  pcl::PolygonMesh pm;
  if (pcl::io::loadPLYFile(file.string(), pm) < 0) return fail(ErrorCode::kIoError, "cannot parse " + file.string());
  return from_pcl(pm);
}

}  // namespace vantage::registration
