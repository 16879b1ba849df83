// Model output: cloud files (PLY, PCD) and the Poisson mesh parse, and the mesh covers what the
// cloud covers (measured by the ground-truth evaluator).
#include <cstdio>
#include <filesystem>
#include <numbers>
#include <string>

#include <unistd.h>

#include <gtest/gtest.h>

#include "bunny_fixture.hpp"
#include "vantage/evaluator/evaluator.hpp"
#include "vantage/registration/surface_output.hpp"
#include "vantage/scene/cloud_io.hpp"

namespace vantage::registration {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

double coverage_of(std::span<const Eigen::Vector3f> truth, std::span<const Eigen::Vector3f> cloud) {
  const auto mask = evaluator::covered_mask(truth, cloud, 0.005);
  std::size_t n = 0;
  for (auto m : mask) n += m;
  return static_cast<double>(n) / static_cast<double>(mask.size());
}

TEST(Output, CloudAndMeshFilesParseAndTheMeshCoversWhatTheCloudCovers) {
  testing::BunnyWorld world;
  RegistrarSettings s;
  s.model.roi = world.roi();
  Registrar reg(s);
  // Eight views around at two heights.
  auto views = testing::ring_views(world.center(), 5, 0.45, 35 * kDeg, 0.0, 72 * kDeg);
  const auto low = testing::ring_views(world.center(), 3, 0.45, 5 * kDeg, 36 * kDeg, 120 * kDeg);
  views.insert(views.end(), low.begin(), low.end());
  for (std::size_t i = 0; i < views.size(); ++i) {
    const auto out = reg.process(world.scan_input({views[i], views[i]}, i + 1));
    // The first view starts the model; every later one registers to it.
    ASSERT_EQ(out.scan.status, i == 0 ? ScanStatus::kModelInitialised : ScanStatus::kRegistered)
        << i << ": " << out.scan.reason_text;
  }
  const auto points = reg.model().points();
  // Per process: two test runs on one machine (two checkouts) must not share the folder.
  const auto dir = std::filesystem::temp_directory_path() / ("vantage_registration_output_test_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);

  ASSERT_TRUE(save_cloud_ply(dir / "model.ply", points).has_value());
  ASSERT_TRUE(save_cloud_pcd(dir / "model.pcd", points).has_value());
  for (const char* name : {"model.ply", "model.pcd"}) {
    auto ours = load_cloud(dir / name);  // PCL's readers
    ASSERT_TRUE(ours.has_value()) << ours.error().describe();
    ASSERT_EQ(ours->size(), points.size());
    EXPECT_EQ((*ours)[10].position_m, points[10].position_m);
    EXPECT_EQ((*ours)[10].observations, points[10].observations);
    auto theirs = scene::read_cloud(dir / name);  // the evaluator's own reader (scene/cloud_io)
    ASSERT_TRUE(theirs.has_value()) << theirs.error().describe();
    EXPECT_EQ(theirs->size(), points.size());
  }

  auto mesh = build_mesh(points, MeshSettings{});
  ASSERT_TRUE(mesh.has_value()) << mesh.error().describe();
  ASSERT_TRUE(save_mesh(dir / "model_mesh.ply", *mesh).has_value());
  ASSERT_TRUE(save_mesh(dir / "model_mesh.stl", *mesh).has_value());
  auto ply = load_mesh(dir / "model_mesh.ply");
  auto stl = load_mesh(dir / "model_mesh.stl");
  ASSERT_TRUE(ply.has_value()) << ply.error().describe();
  ASSERT_TRUE(stl.has_value()) << stl.error().describe();
  EXPECT_EQ(ply->triangles.size(), mesh->triangles.size());
  EXPECT_EQ(ply->vertices.size(), mesh->vertices.size());
  EXPECT_EQ(stl->triangles.size(), mesh->triangles.size());

  const auto truth = evaluator::sample_surface(world.object_mesh(), 10000, 1);
  std::vector<Eigen::Vector3f> cloud;
  for (const auto& p : points) cloud.push_back(p.position_m);
  const auto mesh_samples = evaluator::sample_surface(*ply, 300000, 2);
  const double cloud_cov = coverage_of(truth.points, cloud);
  const double mesh_cov = coverage_of(truth.points, mesh_samples.points);
  const evaluator::SurfaceDistance surface(world.object_mesh());
  const auto cloud_acc = evaluator::accuracy(surface, cloud);
  const auto mesh_acc = evaluator::accuracy(surface, mesh_samples.points);
  std::printf("model %zu points, mesh %zu triangles; coverage (5 mm): cloud %.4f, mesh %.4f; accuracy mean/p95: "
              "cloud %.2f/%.2f mm, mesh %.2f/%.2f mm\n",
              points.size(), mesh->triangles.size(), cloud_cov, mesh_cov, 1e3 * cloud_acc.mean_m, 1e3 * cloud_acc.p95_m,
              1e3 * mesh_acc.mean_m, 1e3 * mesh_acc.p95_m);
  EXPECT_GT(cloud_cov, 0.6);
  EXPECT_GE(mesh_cov, cloud_cov - 0.01);
  EXPECT_LT(mesh_acc.p95_m, 0.004);

  auto gp3 = build_mesh(points, MeshSettings{.method = MeshMethod::kGreedyProjection});
  ASSERT_TRUE(gp3.has_value()) << gp3.error().describe();
  EXPECT_GT(gp3->triangles.size(), 1000u);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace vantage::registration

namespace vantage::registration {
namespace {

// A 3 mm grid of points seen several times, with strays: seen once and alone (dropped), seen once
// beside one other stray (dropped: fewer than two neighbours), seen once but on the surface (kept),
// seen twice and alone (kept: not seen once).
TEST(Outliers, IsolatedPointsSeenOnceAreLeftOutAndNothingElse) {
  std::vector<ModelPoint> points;
  for (int y = 0; y < 10; ++y)
    for (int x = 0; x < 10; ++x) {
      ModelPoint p;
      p.position_m = {0.003f * static_cast<float>(x), 0.003f * static_cast<float>(y), 0.0f};
      p.observations = 4;
      points.push_back(p);
    }
  const auto stray = [&](Eigen::Vector3f at, std::uint32_t seen) {
    ModelPoint p;
    p.position_m = at;
    p.observations = seen;
    points.push_back(p);
  };
  stray({0.015f, 0.015f, 0.05f}, 1);   // 5 cm above the grid, alone
  stray({0.1f, 0.1f, 0.1f}, 1);        // a pair of strays 6 mm apart
  stray({0.1f, 0.106f, 0.1f}, 1);
  stray({0.0135f, 0.0135f, 0.0f}, 1);  // on the surface, seen once
  stray({-0.1f, 0.0f, 0.0f}, 2);       // alone but seen twice
  std::size_t removed = 0;
  const auto kept = without_outliers(points, OutlierSettings{}, &removed);
  EXPECT_EQ(removed, 3u);
  ASSERT_EQ(kept.size(), points.size() - 3);
  EXPECT_EQ(kept[100].position_m, points[103].position_m);  // order kept
  EXPECT_EQ(kept[101].position_m, points[104].position_m);
  for (const auto& p : kept) EXPECT_LT(p.position_m.z(), 0.04f);
}

}  // namespace
}  // namespace vantage::registration
