// The report's 3D view data and the page's readable parts: decimation, the first-view index, short
// reasons, axis labels, the progress line, the page's embedded JSON and script.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <cstring>
#include <string>

#include "vantage/coordinator/report.hpp"
#include "vantage/coordinator/report_view.hpp"

using namespace vantage;
using namespace vantage::coordinator;

namespace {

std::vector<std::uint8_t> unbase64(const std::string& s) {
  static const std::string kTable = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::vector<std::uint8_t> out;
  std::uint32_t acc = 0;
  int bits = 0;
  for (const char c : s) {
    if (c == '=') break;
    acc = (acc << 6) | static_cast<std::uint32_t>(kTable.find(c));
    bits += 6;
    if (bits >= 8) {
      bits -= 8;
      out.push_back(static_cast<std::uint8_t>((acc >> bits) & 0xFF));
    }
  }
  return out;
}

template <typename T>
std::vector<T> typed(const std::string& s) {
  const auto b = unbase64(s);
  std::vector<T> out(b.size() / sizeof(T));
  std::memcpy(out.data(), b.data(), out.size() * sizeof(T));
  return out;
}

std::size_t count(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (auto p = text.find(what); p != std::string::npos; p = text.find(what, p + 1)) ++n;
  return n;
}

}  // namespace

TEST(ReportView, DecimatePointsKeepsOnePerCellAndHonoursTheCap) {
  std::vector<Eigen::Vector3f> cube;  // 10 x 10 x 10 points 1 mm apart, off the 5 mm cell borders
  for (int x = 0; x < 10; ++x)
    for (int y = 0; y < 10; ++y)
      for (int z = 0; z < 10; ++z) cube.emplace_back(0.0005f + 0.001f * x, 0.0005f + 0.001f * y, 0.0005f + 0.001f * z);
  EXPECT_EQ(decimate_points(cube, 0.005, 1000).size(), 8u);
  EXPECT_EQ(decimate_points(cube, 0.0001, 5000).size(), 1000u);
  const auto capped = decimate_points(cube, 0.001, 100);
  EXPECT_LE(capped.size(), 100u);
  EXPECT_GE(capped.size(), 8u);
}

TEST(ReportView, DecimateMeshStaysWithinTheCapAndTheBounds) {
  geometry::TriangleMesh plane;  // 100 x 100 quads over 1 m
  for (int y = 0; y <= 100; ++y)
    for (int x = 0; x <= 100; ++x) plane.vertices.emplace_back(0.01f * x, 0.01f * y, 0.0f);
  for (int y = 0; y < 100; ++y)
    for (int x = 0; x < 100; ++x) {
      const int a = y * 101 + x;
      plane.triangles.emplace_back(a, a + 1, a + 102);
      plane.triangles.emplace_back(a, a + 102, a + 101);
    }
  ASSERT_EQ(plane.size(), 20000u);
  EXPECT_EQ(decimate_mesh(plane, 0.05, 20000).size(), 20000u);  // small enough already: kept
  const auto small = decimate_mesh(plane, 0.005, 2000);
  EXPECT_LE(small.size(), 2000u);
  EXPECT_GT(small.size(), 50u);
  const auto b = small.bounds();
  EXPECT_GE(b.min().x(), -1e-6f);
  EXPECT_LE(b.max().x(), 1.0f + 1e-6f);
  for (const auto& t : small.triangles) {
    EXPECT_LT(t.maxCoeff(), static_cast<int>(small.vertices.size()));
    EXPECT_TRUE(t.x() != t.y() && t.y() != t.z() && t.x() != t.z());
  }
}

TEST(ReportView, FirstSeenGivesTheFirstViewThatHeldEachPoint) {
  const std::vector<Eigen::Vector3f> model{{0.0105f, 0, 0}, {0.1005f, 0, 0}, {0.5005f, 0, 0}, {0.0395f, 0.0005f, 0.0005f}};
  FirstSeen first(model, 0.004);
  first.add_view(1, std::vector<Eigen::Vector3f>{{0.0101f, 0.0001f, 0}});     // point 0's cell
  first.add_view(2, std::vector<Eigen::Vector3f>{{0.0102f, 0, 0}, {0.0405f, 0.0005f, 0.0005f}});  // point 3: next cell over
  first.add_view(3, std::vector<Eigen::Vector3f>{{0.1001f, 0, 0}, {0.0103f, 0, 0}});
  first.add_view(4, std::vector<Eigen::Vector3f>{{0.1002f, 0, 0}});
  EXPECT_EQ(first.views(), (std::vector<std::uint16_t>{1, 3, 0, 2}));
}

TEST(ReportView, ShortReasonKeepsTheClausesAndDropsTheirDetails) {
  const std::string note =
      "registration refused: discarded (too_few_points): 0 points inside the ROI, need 200; no budget left for views "
      "within 0.25 m; no modelling view reachable (unreachable in the known free space: no view reachable: unreachable "
      "in the known free space (best of 100 candidates; goals 0.02 s, queries 0.01 s); goal 0: 10 goals touch unknown)";
  const auto r = short_reason(false, true, true, note);
  EXPECT_EQ(r.status, "not fused, explored");
  EXPECT_EQ(r.line,
            "registration refused: discarded (too_few_points); no budget left for views within 0.25 m; no modelling view "
            "reachable");
  EXPECT_EQ(short_reason(true, false, true, "").status, "fused, moved");
  EXPECT_EQ(short_reason(true, false, false, "x; motion rejected: joint 3 beyond its limit").status,
            "fused, motion rejected");
  const auto cut = short_reason(true, false, true, std::string(300, 'a'), 50);
  EXPECT_EQ(cut.line.size(), 50u);
  EXPECT_EQ(cut.line.substr(47), "...");
}

TEST(ReportView, AxisLabelsStayFewAt150Views) {
  const auto t = axis_ticks(150);
  EXPECT_LE(t.size(), 16u);
  EXPECT_EQ(t.front(), 1);
  EXPECT_EQ(t.back(), 150);
  EXPECT_EQ(t[1], 10);
  EXPECT_EQ(axis_ticks(7), (std::vector<int>{1, 2, 3, 4, 5, 6, 7}));
  EXPECT_LE(axis_ticks(1000).size(), 16u);
}

TEST(ReportView, ProgressLineFitsTheHeartbeat) {
  IterationRecord r;
  r.iteration = 12;
  r.phase = Phase::kExploration;
  r.coverage_estimate = 0.8534;
  r.targets = 120;
  r.registered = true;
  r.moved = true;
  r.note = "no modelling view reachable (all goals in collision)";
  EXPECT_EQ(progress_line(r, 150),
            "iteration 12/150 | exploration | estimate 85.3 % | 120 targets | fused, explored: no modelling view reachable");
  r.note = std::string(400, 'x');
  EXPECT_LE(progress_line(r, 150).size(), 255u);
}

TEST(ReportView, PageCarriesTheViewDataAndASafeScript) {
  ReportInput in;
  in.run_id = "t";
  in.scene = "bunny";
  for (int i = 1; i <= 150; ++i) {
    IterationRecord r;
    r.iteration = i;
    r.coverage_estimate = i / 150.0;
    r.moved = true;
    r.registered = i % 2 == 0;
    r.phase = i % 10 == 0 ? Phase::kExploration : Phase::kModelling;
    r.cartesian_path_m = 0.1;
    r.note = i == 5 ? "no modelling view reachable (all goals in collision or unknown space: a long story)" : "";
    in.run.iterations.push_back(r);
  }
  View3D view;
  view.center_m = {0.5, 0.0, 0.3};
  view.model_points = {{0.5f, 0.0f, 0.3f}, {0.51234f, -0.0101f, 0.3333f}, {0.6f, 0.1f, 0.2f}};
  view.first_view = {7, 2, 0};
  view.scan_poses.assign(150, geometry::Pose::Identity());
  view.sensor_path.assign(150, {});
  in.view = view;
  const std::string html = report_html(in, {"body{}", "window.t = '</script>';"});

  // The script's "</script" cannot end its element early.
  EXPECT_EQ(count(html, "window.t = '<\\/script>';"), 1u);
  // 150 views: the coverage axis labels 16 of them (1, 10, ..., 150), not 150.
  const auto plot = html.substr(html.find("<h2>Coverage against views"), html.find("<h2>Time per stage") -
                                                                             html.find("<h2>Coverage against views"));
  EXPECT_EQ(count(plot, "text-anchor='middle'>150</text>"), 1u);
  EXPECT_EQ(count(plot, "text-anchor='middle'>149</text>"), 0u);
  // Exploration views shaded: iterations 10, 20, ..., 150 chose one, so scans 11, 21, ..., 141 are from one.
  EXPECT_EQ(count(plot, "from an exploration view</title>"), 14u);
  // The long reason is folded behind its short form.
  EXPECT_EQ(count(html, "<details><summary>no modelling view reachable</summary>"), 1u);

  const auto begin = html.find("<script type='application/json' id='vantage-view'>");
  ASSERT_NE(begin, std::string::npos);
  const auto start = html.find('>', begin) + 1;
  const auto j = nlohmann::json::parse(html.substr(start, html.find("</script>", start) - start));
  // Sorted by first view (2, then 7), the never-seen point last: one point each for views 2 and 7.
  const auto per_view = typed<std::uint32_t>(j.at("first_view_counts").get<std::string>());
  EXPECT_EQ(per_view, (std::vector<std::uint32_t>{0, 1, 0, 0, 0, 0, 1}));
  const auto q = typed<std::int16_t>(j.at("points").get<std::string>());
  ASSERT_EQ(q.size(), 9u);
  const double quantum = j.at("quantum_m").get<double>();
  EXPECT_NEAR(q[0] * quantum + 0.5, 0.51234, 0.6 * quantum);  // the point view 2 held first
  EXPECT_NEAR(q[1] * quantum + 0.0, -0.0101, 0.6 * quantum);
  EXPECT_NEAR(q[2] * quantum + 0.3, 0.3333, 0.6 * quantum);
  EXPECT_EQ(typed<std::uint32_t>(j.at("path_offsets").get<std::string>()).size(), 151u);
}
