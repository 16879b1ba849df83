#include "shapes.hpp"

#include <assimp/Importer.hpp>
#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <cmath>
#include <numbers>

namespace vantage::kinematics::detail {

using geometry::TriangleMesh;

TriangleMesh box_mesh(const Eigen::Vector3d& h) {
  TriangleMesh m;
  for (int i = 0; i < 8; ++i) {
    m.vertices.emplace_back(static_cast<float>((i & 1) ? h.x() : -h.x()), static_cast<float>((i & 2) ? h.y() : -h.y()),
                            static_cast<float>((i & 4) ? h.z() : -h.z()));
  }
  // Two triangles per face, outward normals.
  const int faces[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& f : faces) {
    m.triangles.emplace_back(f[0], f[1], f[2]);
    m.triangles.emplace_back(f[0], f[2], f[3]);
  }
  return m;
}

TriangleMesh cylinder_mesh(double radius_m, double length_m, int sides) {
  TriangleMesh m;
  // Circumscribed polygon: its edges touch the circle, so the prism contains the cylinder.
  const double r = radius_m / std::cos(std::numbers::pi / sides);
  const double hz = 0.5 * length_m;
  for (int i = 0; i < sides; ++i) {
    const double a = 2.0 * std::numbers::pi * i / sides;
    m.vertices.emplace_back(static_cast<float>(r * std::cos(a)), static_cast<float>(r * std::sin(a)), static_cast<float>(-hz));
    m.vertices.emplace_back(static_cast<float>(r * std::cos(a)), static_cast<float>(r * std::sin(a)), static_cast<float>(hz));
  }
  const int bottom = static_cast<int>(m.vertices.size());
  m.vertices.emplace_back(0.f, 0.f, static_cast<float>(-hz));
  m.vertices.emplace_back(0.f, 0.f, static_cast<float>(hz));
  for (int i = 0; i < sides; ++i) {
    const int j = (i + 1) % sides;
    m.triangles.emplace_back(2 * i, 2 * j, 2 * j + 1);
    m.triangles.emplace_back(2 * i, 2 * j + 1, 2 * i + 1);
    m.triangles.emplace_back(bottom, 2 * j, 2 * i);
    m.triangles.emplace_back(bottom + 1, 2 * i + 1, 2 * j + 1);
  }
  return m;
}

TriangleMesh sphere_mesh(double radius_m, int segments) {
  TriangleMesh m;
  // A latitude/longitude polyhedron scaled so that its faces lie outside the sphere.
  const int n_lat = segments / 2;
  const int n_lon = segments;
  const double r = radius_m / (std::cos(std::numbers::pi / n_lon) * std::cos(std::numbers::pi / (2.0 * n_lat))) * 1.01;
  for (int i = 0; i <= n_lat; ++i) {
    const double th = std::numbers::pi * i / n_lat;
    for (int j = 0; j < n_lon; ++j) {
      const double ph = 2.0 * std::numbers::pi * j / n_lon;
      m.vertices.emplace_back(static_cast<float>(r * std::sin(th) * std::cos(ph)),
                              static_cast<float>(r * std::sin(th) * std::sin(ph)), static_cast<float>(r * std::cos(th)));
    }
  }
  for (int i = 0; i < n_lat; ++i) {
    for (int j = 0; j < n_lon; ++j) {
      const int a = i * n_lon + j, b = i * n_lon + (j + 1) % n_lon;
      const int c = (i + 1) * n_lon + j, d = (i + 1) * n_lon + (j + 1) % n_lon;
      if (i > 0) m.triangles.emplace_back(a, c, b);
      if (i + 1 < n_lat) m.triangles.emplace_back(b, c, d);
    }
  }
  return m;
}

Expected<TriangleMesh> load_mesh_file(const std::filesystem::path& file, const Eigen::Vector3d& scale) {
  Assimp::Importer importer;
  const aiScene* scene = importer.ReadFile(file.string(), aiProcess_Triangulate | aiProcess_JoinIdenticalVertices);
  if (scene == nullptr || scene->mRootNode == nullptr) {
    return fail(ErrorCode::kIoError, "cannot read mesh " + file.string() + ": " + importer.GetErrorString());
  }
  TriangleMesh out;
  // Walk the node tree so that node transforms (used by some formats) are applied.
  auto visit = [&](auto&& self, const aiNode* node, const aiMatrix4x4& parent) -> void {
    const aiMatrix4x4 T = parent * node->mTransformation;
    for (unsigned k = 0; k < node->mNumMeshes; ++k) {
      const aiMesh* mesh = scene->mMeshes[node->mMeshes[k]];
      const int base = static_cast<int>(out.vertices.size());
      for (unsigned v = 0; v < mesh->mNumVertices; ++v) {
        const aiVector3D p = T * mesh->mVertices[v];
        out.vertices.emplace_back(static_cast<float>(p.x * scale.x()), static_cast<float>(p.y * scale.y()),
                                  static_cast<float>(p.z * scale.z()));
      }
      for (unsigned f = 0; f < mesh->mNumFaces; ++f) {
        const aiFace& face = mesh->mFaces[f];
        if (face.mNumIndices != 3) continue;  // points and lines carry no surface
        out.triangles.emplace_back(base + static_cast<int>(face.mIndices[0]), base + static_cast<int>(face.mIndices[1]),
                                   base + static_cast<int>(face.mIndices[2]));
      }
    }
    for (unsigned c = 0; c < node->mNumChildren; ++c) self(self, node->mChildren[c], T);
  };
  visit(visit, scene->mRootNode, aiMatrix4x4());
  if (out.triangles.empty()) return fail(ErrorCode::kIoError, "mesh " + file.string() + " has no triangles");
  return out;
}

}  // namespace vantage::kinematics::detail
