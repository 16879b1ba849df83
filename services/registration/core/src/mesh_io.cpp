// Mesh files without PCL: binary PLY and binary STL writers, a strict binary STL reader.
#include <algorithm>
#include <cstring>
#include <fstream>

#include "mesh_bridge.hpp"
#include "vantage/core/path.hpp"
#include "vantage/registration/surface_output.hpp"

namespace vantage::registration {

namespace {

Expected<void> check_mesh(const geometry::TriangleMesh& mesh) {
  if (mesh.empty()) return fail(ErrorCode::kInvalidArgument, "empty mesh");
  const int nv = static_cast<int>(mesh.vertices.size());
  for (const auto& t : mesh.triangles)
    if ((t.array() < 0).any() || (t.array() >= nv).any())
      return fail(ErrorCode::kInvalidArgument, "triangle index out of range");
  return {};
}

// Files and hosts here are little-endian (x86-64, arm64), so raw writes are the file format.
template <typename T>
void put(std::ofstream& out, const T& v) {
  out.write(reinterpret_cast<const char*>(&v), sizeof(T));
}

}  // namespace

Expected<void> save_mesh(const std::filesystem::path& file, const geometry::TriangleMesh& mesh) {
  if (auto ok = check_mesh(mesh); !ok) return ok;
  const std::string ext = lower_extension(file);
  std::ofstream out(file, std::ios::binary | std::ios::trunc);
  if (!out) return fail(ErrorCode::kIoError, "cannot write " + file.string());
  if (ext == ".ply") {
    out << "ply\nformat binary_little_endian 1.0\ncomment vantage registration model mesh\n"
        << "element vertex " << mesh.vertices.size() << "\nproperty float x\nproperty float y\nproperty float z\n"
        << "element face " << mesh.triangles.size() << "\nproperty list uchar int vertex_indices\nend_header\n";
    for (const auto& v : mesh.vertices) out.write(reinterpret_cast<const char*>(v.data()), 3 * sizeof(float));
    for (const auto& t : mesh.triangles) {
      put(out, std::uint8_t{3});
      out.write(reinterpret_cast<const char*>(t.data()), 3 * sizeof(int));
    }
  } else if (ext == ".stl") {
    char header[80] = {};
    std::strncpy(header, "vantage registration model mesh", sizeof(header) - 1);
    out.write(header, sizeof(header));
    put(out, static_cast<std::uint32_t>(mesh.triangles.size()));
    for (const auto& t : mesh.triangles) {
      const Eigen::Vector3f& a = mesh.vertices[static_cast<std::size_t>(t.x())];
      const Eigen::Vector3f& b = mesh.vertices[static_cast<std::size_t>(t.y())];
      const Eigen::Vector3f& c = mesh.vertices[static_cast<std::size_t>(t.z())];
      Eigen::Vector3f n = (b - a).cross(c - a);
      const float len = n.norm();
      n = len > 0.0f ? Eigen::Vector3f(n / len) : Eigen::Vector3f::Zero();
      out.write(reinterpret_cast<const char*>(n.data()), 12);
      out.write(reinterpret_cast<const char*>(a.data()), 12);
      out.write(reinterpret_cast<const char*>(b.data()), 12);
      out.write(reinterpret_cast<const char*>(c.data()), 12);
      put(out, std::uint16_t{0});
    }
  } else {
    return fail(ErrorCode::kInvalidArgument, file.string() + ": extension must be .ply or .stl");
  }
  if (!out) return fail(ErrorCode::kIoError, "write failed: " + file.string());
  return {};
}

Expected<geometry::TriangleMesh> load_mesh(const std::filesystem::path& file) {
  const std::string ext = lower_extension(file);
  if (ext == ".ply") return load_mesh_ply_pcl(file);
  if (ext != ".stl") return fail(ErrorCode::kInvalidArgument, file.string() + ": extension must be .ply or .stl");
  std::ifstream in(file, std::ios::binary);
  if (!in) return fail(ErrorCode::kNotFound, "cannot open " + file.string());
  in.seekg(0, std::ios::end);
  const auto size = static_cast<std::uint64_t>(in.tellg());
  in.seekg(80);
  std::uint32_t count = 0;
  in.read(reinterpret_cast<char*>(&count), sizeof(count));
  if (!in || size != 84 + 50ull * count)
    return fail(ErrorCode::kInvalidArgument, file.string() + ": not a binary STL (size does not match its triangle count)");
  geometry::TriangleMesh mesh;
  mesh.vertices.reserve(3ull * count);
  mesh.triangles.reserve(count);
  for (std::uint32_t i = 0; i < count; ++i) {
    float f[12];
    std::uint16_t attr = 0;
    in.read(reinterpret_cast<char*>(f), sizeof(f));
    in.read(reinterpret_cast<char*>(&attr), sizeof(attr));
    const int base = static_cast<int>(mesh.vertices.size());
    for (int k = 1; k < 4; ++k) mesh.vertices.emplace_back(f[3 * k], f[3 * k + 1], f[3 * k + 2]);
    mesh.triangles.emplace_back(base, base + 1, base + 2);
  }
  if (!in) return fail(ErrorCode::kIoError, file.string() + ": truncated");
  return mesh;
}

}  // namespace vantage::registration
