// vantage_decimate: makes a scene mesh of a few thousand triangles from a scanned model (quadric
// error edge collapse, decimate.hpp) and writes it as ASCII PLY. config/scenes/meshes/make.sh runs
// it for the meshes shipped there.

#include <CLI/CLI.hpp>
#include <cstdio>
#include <fmt/format.h>
#include <fstream>

#include "vantage/core/process.hpp"
#include "vantage/scene/mesh_io.hpp"
#include "vantage/tools/decimate.hpp"

namespace {

int run_tool(int argc, char** argv) {
  CLI::App app{"Decimates a triangle mesh (PLY, OFF, STL, OBJ, ...) to a target triangle count; writes ASCII PLY"};
  std::string in, out, comment;
  vantage::tools::DecimateSettings settings;
  app.add_option("input", in, "mesh file")->required();
  app.add_option("output", out, "PLY file to write")->required();
  app.add_option("--triangles", settings.target_triangles, "target triangle count")->capture_default_str();
  app.add_option("--comment", comment, "a comment line for the PLY header (provenance)");
  CLI11_PARSE(app, argc, argv);

  auto mesh = vantage::scene::load_mesh(in);
  if (!mesh) {
    std::fprintf(stderr, "vantage_decimate: %s: %s\n", in.c_str(), mesh.error().message.c_str());
    return 1;
  }
  const auto result = vantage::tools::decimate(*mesh, settings);
  std::ofstream file(out);
  file << "ply\nformat ascii 1.0\n";
  if (!comment.empty()) file << "comment " << comment << '\n';
  file << fmt::format("comment decimated by vantage_decimate --triangles {} from {} vertices, {} triangles\n",
                      settings.target_triangles, mesh->vertices.size(), mesh->triangles.size());
  file << "element vertex " << result.mesh.vertices.size() << "\nproperty float x\nproperty float y\nproperty float z\n";
  file << "element face " << result.mesh.triangles.size() << "\nproperty list uchar int vertex_indices\nend_header\n";
  for (const auto& p : result.mesh.vertices) file << fmt::format("{:.6g} {:.6g} {:.6g}\n", p.x(), p.y(), p.z());
  for (const auto& t : result.mesh.triangles) file << fmt::format("3 {} {} {}\n", t[0], t[1], t[2]);
  file.close();
  if (!file) {
    std::fprintf(stderr, "vantage_decimate: cannot write %s\n", out.c_str());
    return 1;
  }
  const auto box = result.mesh.bounds();
  std::printf("%s: %zu vertices, %zu triangles (area %.6g) -> %zu vertices, %zu triangles (area %.6g), %zu collapses, "
              "%zu refused; extent %.4g x %.4g x %.4g\n",
              out.c_str(), mesh->vertices.size(), mesh->triangles.size(), mesh->area(), result.mesh.vertices.size(),
              result.mesh.triangles.size(), result.mesh.area(), result.collapses, result.refused, box.sizes().x(),
              box.sizes().y(), box.sizes().z());
  return 0;
}

}  // namespace

// The one catch ladder (docs/contracts.md, "Exit codes"): nothing this process throws ends in std::terminate.
int main(int argc, char** argv) {
  return vantage::run_main("decimate", [&] { return run_tool(argc, argv); });
}
