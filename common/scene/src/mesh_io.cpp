#include "vantage/scene/mesh_io.hpp"

#include "vantage/scene/cloud_io.hpp"
#include "vantage/core/path.hpp"

#include <assimp/Importer.hpp>
#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <string>
#include <system_error>

namespace vantage::scene {
namespace {

void collect(const aiScene* scene, const aiNode* node, const aiMatrix4x4& parent, geometry::TriangleMesh& out) {
  const aiMatrix4x4 T = parent * node->mTransformation;
  for (unsigned k = 0; k < node->mNumMeshes; ++k) {
    const aiMesh* mesh = scene->mMeshes[node->mMeshes[k]];
    const int base = static_cast<int>(out.vertices.size());
    for (unsigned i = 0; i < mesh->mNumVertices; ++i) {
      const aiVector3D p = T * mesh->mVertices[i];
      out.vertices.emplace_back(p.x, p.y, p.z);
    }
    for (unsigned f = 0; f < mesh->mNumFaces; ++f) {
      const aiFace& face = mesh->mFaces[f];
      if (face.mNumIndices != 3) continue;  // points and lines left by the triangulation
      out.triangles.emplace_back(base + static_cast<int>(face.mIndices[0]), base + static_cast<int>(face.mIndices[1]),
                                 base + static_cast<int>(face.mIndices[2]));
    }
  }
  for (unsigned c = 0; c < node->mNumChildren; ++c) collect(scene, node->mChildren[c], T, out);
}

}  // namespace

Expected<geometry::TriangleMesh> load_mesh(const std::filesystem::path& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) {
    return fail(ErrorCode::kNotFound, "mesh file " + path.string() + " does not exist");
  }
  // PLY through our own reader: assimp 5.2.5 misreads some binary PLY meshes (faces of 0 or 1
  // index) and then aborts the process in its triangulation.
  if (lower_extension(path) == ".ply") return read_ply_mesh(path);
  Assimp::Importer importer;
  const aiScene* scene = importer.ReadFile(
      path.string(), aiProcess_Triangulate | aiProcess_JoinIdenticalVertices | aiProcess_SortByPType);
  if (!scene || !scene->mRootNode || (scene->mFlags & AI_SCENE_FLAGS_INCOMPLETE)) {
    return fail(ErrorCode::kIoError, "cannot read mesh " + path.string() + ": " + importer.GetErrorString());
  }
  geometry::TriangleMesh mesh;
  collect(scene, scene->mRootNode, aiMatrix4x4(), mesh);
  if (mesh.empty()) return fail(ErrorCode::kIoError, "mesh " + path.string() + " holds no triangles");
  return mesh;
}

}  // namespace vantage::scene
