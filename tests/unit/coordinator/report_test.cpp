#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include "vantage/coordinator/report.hpp"

using namespace vantage::coordinator;

TEST(Report, TableMeansAndJsonCarryTheRun) {
  ReportInput in;
  in.run_id = "test";
  in.scene = "bunny";
  IterationRecord a, b;
  a.iteration = 1;
  a.nbv_s = 0.02;
  a.map_update_s = 0.01;
  a.coverage_estimate = 0.4;
  b.iteration = 2;
  b.nbv_s = 0.04;
  b.map_update_s = 0.03;
  b.coverage_estimate = 0.7;
  in.run.iterations = {a, b};
  in.run.termination = "view budget";
  in.ground_truth = {GroundTruthSample{0.5, 0.55, 0.001, 0.003}, std::nullopt};
  const auto means = stage_means(in.run);
  EXPECT_DOUBLE_EQ(means[2], 0.03);   // NBV
  EXPECT_DOUBLE_EQ(means[4], 0.02);   // map update
  const std::string json = report_json(in);
  EXPECT_NE(json.find("\"termination\": \"view budget\""), std::string::npos);
  EXPECT_NE(json.find("\"scannable_coverage\": 0.55"), std::string::npos);

  const auto folder = std::filesystem::path(VANTAGE_TEST_TMP) / "report";
  in.pictures.emplace_back("front", render_points({{0, 0, 0}, {0.1f, 0, 0}, {0, 0, 0.1f}}, {1, 0, 0}, 64, 48));
  in.recording = RecordingSummary{"run.mcap", 2'500'000, 321, 15, true, "", {{"vantage/sensor/range_image", 3}}};
  ASSERT_TRUE(write_report(in, folder).has_value());
  std::ifstream html(folder / "report.html");
  std::stringstream text;
  text << html.rdbuf();
  EXPECT_NE(text.str().find("Table I"), std::string::npos);
  EXPECT_NE(text.str().find("<a href='run.mcap'>run.mcap</a>: 2.5 MB, 321 messages on 15 channels"), std::string::npos);
  EXPECT_NE(text.str().find("data:image/png;base64,iVBORw0KGgo"), std::string::npos);  // a PNG signature
}

TEST(Render, MeshRenderCoversItsFootprintAndPngIsWellFormed) {
  vantage::geometry::TriangleMesh square;
  square.vertices = {{0, -1, -1}, {0, 1, -1}, {0, 1, 1}, {0, -1, 1}};
  square.triangles = {{0, 1, 2}, {0, 2, 3}};
  const Image img = render_mesh(square, {1, 0, 0}, 100, 100);  // face-on
  int drawn = 0;
  for (std::size_t i = 0; i < img.rgb.size(); i += 3) drawn += img.rgb[i] != 250 ? 1 : 0;
  // The square fills 0.9 * 100 / diagonal(2.83) * 2 = 64 px a side: ~4,050 px.
  EXPECT_NEAR(drawn, 64 * 64, 400);
  const auto png = encode_png(img);
  ASSERT_GT(png.size(), 33u);
  EXPECT_EQ(png[1], 'P');
  EXPECT_EQ(std::string(png.end() - 8, png.end() - 4), "IEND");
}

TEST(Report, JsonRoundTripKeepsTheRun) {
  ReportInput in;
  in.run_id = "r1";
  in.scene = "chair";
  in.method = "volumetric";
  IterationRecord a;
  a.iteration = 1;
  a.phase = Phase::kExploration;
  a.targets = 12;
  a.coverage_estimate = 0.25;
  a.moved = true;
  a.model_version = 7;
  a.modelling_scans_unfused = 6;
  a.note = "no modelling view reachable (unreachable)";
  a.T_world_view = vantage::geometry::from_xyz_rpy({0.1, 0.2, 0.3}, {0.0, 0.0, 0.0});
  a.trajectory.points = {Joints{1, 2, 3, 4, 5, 6}};
  a.trajectory.time_from_start_s = {0.0};
  in.run.iterations = {a};
  in.run.collisions = 0;
  in.run.exploration_views = 1;
  in.run.scans_never_fused = 4;
  in.run.modelling_scans = 9;
  in.run.modelling_scans_unfused = 2;
  in.run.model_stalled = true;
  in.ground_truth = {GroundTruthSample{0.5, 0.6, 0.001, 0.002, 0, 0.0, 0.0004}};
  in.processes = {{"mapping", 0, true, 2}};
  in.outputs = {{"mesh", "model/mesh.ply"}};
  in.scans_beneath = std::vector<int>{1};
  in.recording = RecordingSummary{"run.mcap", 123456789, 4242, 15, false, "cut at offset 99", {{"vantage/status", 40}}};
  const auto back = parse_report_json(report_json(in));
  ASSERT_TRUE(back.has_value()) << back.error().describe();
  EXPECT_EQ(report_json(*back), report_json(in));
  ASSERT_TRUE(back->scans_beneath.has_value());
  EXPECT_EQ(*back->scans_beneath, std::vector<int>{1});
  EXPECT_EQ(back->processes.at(0).restarts, 2);
  EXPECT_DOUBLE_EQ(back->ground_truth.at(0)->accuracy_far_fraction, 0.0004);
  EXPECT_EQ(back->run.scans_never_fused, 4);
  EXPECT_EQ(back->run.modelling_scans, 9);
  EXPECT_EQ(back->run.modelling_scans_unfused, 2);
  EXPECT_TRUE(back->run.model_stalled);
  EXPECT_EQ(back->run.iterations[0].model_version, 7u);
  EXPECT_EQ(back->run.iterations[0].modelling_scans_unfused, 6);
  ASSERT_TRUE(back->recording.has_value());
  EXPECT_EQ(back->recording->bytes, 123456789u);
  EXPECT_EQ(back->recording->messages, 4242u);
  EXPECT_FALSE(back->recording->complete);
  EXPECT_EQ(back->recording->topics, (std::vector<std::pair<std::string, std::uint64_t>>{{"vantage/status", 40}}));

  in.run.iterations[0].T_world_view = vantage::geometry::from_xyz_rpy({0.1, 0.2, 0.3}, {0.1, 0.2, 0.3});
  const auto rotated = parse_report_json(report_json(in));
  ASSERT_TRUE(rotated.has_value());
  EXPECT_LT(vantage::geometry::rotation_angle(rotated->run.iterations[0].T_world_view, in.run.iterations[0].T_world_view),
            1e-12);
  EXPECT_FALSE(parse_report_json("{\"run_id\": 3}").has_value());
}
