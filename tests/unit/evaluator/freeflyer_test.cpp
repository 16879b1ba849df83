// The free flyer (services/evaluator/freeflyer): the real sensor, mapping, model and NBV cores over
// a few views of the bunny, scored by the evaluator.
#include <gtest/gtest.h>

#include "freeflyer.hpp"
#include "vantage/evaluator/evaluator.hpp"
#include "vantage/scene/scene.hpp"
#include "vantage/sensor_model/range_image.hpp"
#include "vantage/sensor_sim/scanner.hpp"

using namespace vantage;

namespace {

const scene::Scene& bunny() {
  static const scene::Scene s = scene::load_scene(std::filesystem::path(VANTAGE_SOURCE_DIR) / "config/scenes/bunny.yaml");
  return s;
}

// A short run's settings: `views` views from `seed`, on two threads.
freeflyer::FlyerSettings short_run(int views, std::uint64_t seed) {
  freeflyer::FlyerSettings settings;
  settings.views = views;
  settings.seed = seed;
  settings.threads = 2;
  return settings;
}

}  // namespace

TEST(FreeFlyer, CoverageRisesViewByViewAndTheFirstViewIsTheSameInEveryRun) {
  freeflyer::FlyerSettings settings = short_run(4, 3);
  const auto run = freeflyer::run(bunny(), settings);
  ASSERT_EQ(run.views.size(), 4u) << run.ended;
  for (std::size_t i = 1; i < run.views.size(); ++i) {
    // The model only grows; its surface refit may move a point by a fraction of a millimetre.
    EXPECT_GE(run.views[i].coverage, run.views[i - 1].coverage - 0.002) << "view " << i + 1;
    EXPECT_GE(run.views[i].model_points, run.views[i - 1].model_points);
    EXPECT_GT(run.views[i - 1].plan_s, 0.0);
  }
  // Three NBV views add a good part of the object to one view's.
  EXPECT_GT(run.views.back().coverage, run.views.front().coverage + 0.15);
  EXPECT_GT(run.views.back().coverage, 0.6);
  EXPECT_LE(run.views.back().coverage, 1.0);
  EXPECT_GT(run.scannable_fraction, 0.9);  // the object alone: almost all of it can be seen

  settings.views = 1;
  const auto one = freeflyer::run(bunny(), settings);
  ASSERT_EQ(one.views.size(), 1u);
  EXPECT_TRUE(one.views[0].T_world_sensor.isApprox(run.views[0].T_world_sensor));
  EXPECT_DOUBLE_EQ(one.views[0].coverage, run.views[0].coverage);
}

// Seed 5's first view sees the bunny against empty space only: before silhouette targets it left
// no target and the paper's method ended there (47.0 % after 10 views).
TEST(FreeFlyer, ALoneObjectsOutlineKeepsThePapersMethodGoing) {
  freeflyer::FlyerSettings settings = short_run(3, 5);
  const auto run = freeflyer::run(bunny(), settings);
  ASSERT_EQ(run.views.size(), 3u) << run.ended;
  EXPECT_EQ(run.ended, "view budget");
  EXPECT_GT(run.views[0].targets, 20u);
  EXPECT_GT(run.views.back().coverage, run.views.front().coverage + 0.2);
  // with range jumps only (the closed loop's setting) it ends where it did
  settings.silhouette_targets = false;
  const auto jumps_only = freeflyer::run(bunny(), settings);
  ASSERT_EQ(jumps_only.views.size(), 1u);
  EXPECT_EQ(jumps_only.ended, "no targets left after view 1");
  EXPECT_EQ(jumps_only.views[0].targets, 0u);
  EXPECT_DOUBLE_EQ(jumps_only.views[0].coverage, run.views[0].coverage);
}

TEST(FreeFlyer, OneViewScoresAsTheEvaluatorScoresThatScanItself) {
  freeflyer::FlyerSettings settings;
  settings.views = 1;
  settings.seed = 5;
  const auto run = freeflyer::run(bunny(), settings);
  ASSERT_EQ(run.views.size(), 1u);
  // The same scan, taken here by the sensor alone at the run's pose, its raw returns in the ROI
  // scored by the evaluator: the fused model (3 mm voxels, surface refit) must score the same
  // within a point; it holds the same surface.
  const scene::Scene s = freeflyer::flyer_scene(bunny());
  sensor_sim::NoiseSettings noise;
  noise.seed = settings.seed;
  sensor_sim::Scanner scanner(s.setup.sensor.spec, noise);
  ASSERT_TRUE(scanner.caster().add_static(s.world.merged()).has_value());
  sensor_sim::ReportedState reported;
  reported.sequence = 1;
  reported.T_world_sensor = run.views[0].T_world_sensor;
  const auto image = scanner.scan(run.views[0].T_world_sensor, reported, {});
  ASSERT_TRUE(image.has_value());
  const Eigen::Vector3d h = *s.setup.roi.half_extents_m;
  const Eigen::AlignedBox3d roi(s.setup.roi.center_m - h, s.setup.roi.center_m + h);
  std::vector<Eigen::Vector3f> raw;
  for (const auto& p : sensor_model::to_points(*image, scanner.rays())) {
    if (roi.contains(p.point.cast<double>())) raw.push_back(p.point);
  }
  ASSERT_GT(raw.size(), 1000u);
  evaluator::EvaluatorSettings es;
  es.compute_scannable = false;
  const auto judge = evaluator::Evaluator::create(s, es);
  ASSERT_TRUE(judge) << judge.error().message;
  const auto report = judge->evaluate(raw);
  EXPECT_GT(report.coverage, 0.15);
  EXPECT_NEAR(run.views[0].coverage, report.coverage, 0.01);
}

TEST(FreeFlyer, BadMethodIsRefused) {
  freeflyer::FlyerSettings settings;
  settings.method = "greedy";
  EXPECT_THROW(freeflyer::run(bunny(), settings), ConfigError);
}
