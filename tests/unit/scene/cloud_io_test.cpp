// The cloud and PLY mesh files without PCL or assimp: PLY (ascii, binary either endian, any scalar
// types) and PCD round trips, a shipped mesh read like assimp reads it, polygons as fans, and bad files
// refused with a reason.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>

#include <unistd.h>

#include "vantage/scene/cloud_io.hpp"
#include "vantage/scene/mesh_io.hpp"
#include "vantage/scene/primitives.hpp"

namespace vantage::scene {
namespace {

const std::filesystem::path kScenes = std::filesystem::path(VANTAGE_SOURCE_DIR) / "config/scenes";

TEST(CloudIo, RoundTripsAndErrors) {
  const auto dir = std::filesystem::temp_directory_path() / ("vantage_cloud_io_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const auto pts = make_sphere(0.5, 2).vertices;
  for (bool binary : {true, false}) {
    ASSERT_TRUE(write_ply(dir / "a.ply", pts, binary));
    auto back = read_cloud(dir / "a.ply");
    ASSERT_TRUE(back) << back.error().message;
    ASSERT_EQ(back->size(), pts.size());
    for (std::size_t i = 0; i < pts.size(); ++i) EXPECT_NEAR(((*back)[i] - pts[i]).norm(), 0.0, binary ? 0.0 : 1e-5);
    ASSERT_TRUE(write_pcd(dir / "a.PCD", pts, binary));
    back = read_cloud(dir / "a.PCD");
    ASSERT_TRUE(back) << back.error().message;
    ASSERT_EQ(back->size(), pts.size());
    for (std::size_t i = 0; i < pts.size(); ++i) EXPECT_NEAR(((*back)[i] - pts[i]).norm(), 0.0, binary ? 0.0 : 1e-5);
  }
  // A mesh PLY: its vertices.
  auto bunny = read_cloud(kScenes / "meshes/bunny.ply");
  ASSERT_TRUE(bunny);
  EXPECT_EQ(bunny->size(), 1839u);
  // Big-endian doubles with an extra property and a NaN point (dropped).
  {
    std::ofstream f(dir / "be.ply", std::ios::binary);
    f << "ply\nformat binary_big_endian 1.0\nelement vertex 2\nproperty double x\nproperty double y\n"
         "property double z\nproperty uchar red\nend_header\n";
    auto put = [&](double v) {
      unsigned char b[8];
      std::memcpy(b, &v, 8);
      std::reverse(b, b + 8);
      f.write(reinterpret_cast<char*>(b), 8);
    };
    put(1.5); put(-2.0); put(0.25); f.put(7);
    put(NAN); put(0); put(0); f.put(1);
  }
  auto be = read_cloud(dir / "be.ply");
  ASSERT_TRUE(be) << be.error().message;
  ASSERT_EQ(be->size(), 1u);
  EXPECT_EQ((*be)[0], Eigen::Vector3f(1.5f, -2.0f, 0.25f));
  // Errors.
  EXPECT_EQ(read_cloud(dir / "none.ply").error().code, ErrorCode::kNotFound);
  EXPECT_EQ(read_cloud(dir / "a.xyz").error().code, ErrorCode::kInvalidArgument);
  {
    std::ofstream f(dir / "bad.ply");
    f << "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nend_header\n1 2 3\n";
  }
  EXPECT_EQ(read_cloud(dir / "bad.ply").error().code, ErrorCode::kIoError);
  {
    std::ofstream f(dir / "c.pcd");
    f << "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 1\nHEIGHT 1\nPOINTS 1\nDATA binary_compressed\n";
  }
  EXPECT_EQ(read_cloud(dir / "c.pcd").error().code, ErrorCode::kIoError);
  std::filesystem::remove_all(dir);
}

// Counts in a header are checked against the file before anything is sized by them (these sized
// vectors of terabytes, cast 1e300 to an integer, or read past a point's bytes). Each file is a
// few dozen bytes; each is refused with the reason.
TEST(CloudIo, HeaderCountsBeyondTheFileAreRefused) {
  const auto dir = std::filesystem::temp_directory_path() / ("vantage_cloud_counts_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const auto refused = [&](const std::string& name, const std::string& text, const std::string& reason) {
    const auto file = dir / name;
    std::ofstream(file, std::ios::binary) << text;
    // A PLY's faces are read only for a mesh: the error is the mesh reader's when the cloud reads.
    std::string error;
    if (name.ends_with(".pcd")) {
      const auto r = read_pcd(file);
      ASSERT_FALSE(r) << name;
      error = r.error().message;
    } else if (const auto cloud = read_ply(file); !cloud) {
      error = cloud.error().message;
    } else {
      const auto mesh = read_ply_mesh(file);
      ASSERT_FALSE(mesh) << name;
      error = mesh.error().message;
    }
    EXPECT_NE(error.find(reason), std::string::npos) << name << ": " << error;
  };
  const std::string ply = "ply\nformat ascii 1.0\n";
  refused("rows.ply", ply + "element vertex 100000000000\nproperty float x\nproperty float y\nproperty float z\nend_header\n0 0 0\n",
          "declares 100000000000 rows");
  refused("list.ply", ply + "element vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
                            "element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n"
                            "1000000000000 0 1 2\n",
          "a list of 1000000000000 values");
  refused("huge_index.ply", ply + "element vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
                                  "element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n"
                                  "3 0 1 1e300\n",
          "has vertex index -1");
  const std::string pcd = "VERSION 0.7\nFIELDS x y z\nTYPE F F F\n";
  refused("points.pcd", pcd + "SIZE 4 4 4\nCOUNT 1 1 1\nPOINTS 100000000000\nDATA binary\n", "POINTS 100000000000 is more");
  refused("size.pcd", pcd + "SIZE 4 4 1000000000000000\nCOUNT 1 1 1\nPOINTS 1\nDATA binary\n", "has SIZE 1000000000000000");
  refused("count.pcd", "VERSION 0.7\nFIELDS y z x\nTYPE F F F\nSIZE 4 4 8\nCOUNT 1 1 0\nPOINTS 1\nDATA binary\n12345678",
          "field x has COUNT 0");
  std::filesystem::remove_all(dir);
}

TEST(CloudIo, PlyMeshFacesAreReadWithPolygonsAsFans) {
  const auto dir = std::filesystem::temp_directory_path() / ("vantage_ply_mesh_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  // The bunny's own mesh (ascii): every face of the file, as load_mesh gives it for the scene.
  const auto shipped = read_ply_mesh(kScenes / "meshes/bunny.ply");
  ASSERT_TRUE(shipped) << shipped.error().message;
  EXPECT_EQ(shipped->vertices.size(), 1839u);
  EXPECT_EQ(shipped->size(), 3674u);  // the header's face count: all triangles
  const auto loaded = load_mesh(kScenes / "meshes/bunny.ply");
  ASSERT_TRUE(loaded);
  EXPECT_EQ(loaded->size(), shipped->size());
  EXPECT_DOUBLE_EQ(loaded->area(), shipped->area());
  // Binary little endian: a unit square as one quad (two triangles), a two-index face (no area,
  // dropped), a triangle, and a triangle on a NaN vertex (dropped); uint face counts, int indices.
  auto write = [&](const std::filesystem::path& file, int bad_index) {
    std::ofstream f(file, std::ios::binary);
    f << "ply\nformat binary_little_endian 1.0\nelement vertex 6\nproperty float x\nproperty float y\n"
         "property float z\nelement face 4\nproperty list uint int vertex_indices\nend_header\n";
    const float v[6][3] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0, 0, 1}, {NAN, 0, 0}};
    f.write(reinterpret_cast<const char*>(v), sizeof v);
    auto face = [&](std::initializer_list<std::int32_t> idx) {
      const auto n = static_cast<std::uint32_t>(idx.size());
      f.write(reinterpret_cast<const char*>(&n), 4);
      for (std::int32_t i : idx) f.write(reinterpret_cast<const char*>(&i), 4);
    };
    face({0, 1, 2, 3});
    face({0, 1});
    face({0, 1, bad_index});
    face({0, 4, 5});
  };
  write(dir / "m.ply", 4);
  const auto m = read_ply_mesh(dir / "m.ply");
  ASSERT_TRUE(m) << m.error().message;
  ASSERT_EQ(m->size(), 3u);
  EXPECT_EQ(m->triangles[0], Eigen::Vector3i(0, 1, 2));
  EXPECT_EQ(m->triangles[1], Eigen::Vector3i(0, 2, 3));
  EXPECT_EQ(m->triangles[2], Eigen::Vector3i(0, 1, 4));
  EXPECT_NEAR(m->area(), 1.5, 1e-6);
  write(dir / "bad.ply", 6);  // one past the last vertex
  const auto bad = read_ply_mesh(dir / "bad.ply");
  ASSERT_FALSE(bad);
  EXPECT_EQ(bad.error().code, ErrorCode::kIoError);
  EXPECT_NE(bad.error().message.find("face 2"), std::string::npos) << bad.error().message;
  // An ascii face row that ends early is an error, not a triangle on a guessed vertex.
  {
    std::ofstream f(dir / "short.ply");
    f << "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
         "element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1\n";
  }
  EXPECT_EQ(read_ply_mesh(dir / "short.ply").error().code, ErrorCode::kIoError);
  // A point cloud has no faces: no mesh.
  ASSERT_TRUE(write_ply(dir / "cloud.ply", std::vector<Eigen::Vector3f>{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}));
  EXPECT_EQ(read_ply_mesh(dir / "cloud.ply").error().code, ErrorCode::kIoError);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace vantage::scene
