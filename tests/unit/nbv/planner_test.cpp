// The planner facade on the box scene: the paper's method, the baselines, and bad input.
#include <set>
#include <string>

#include <gtest/gtest.h>

#include "box_scene.hpp"
#include "vantage/map/probabilistic_map.hpp"
#include "vantage/map/scan_integrator.hpp"
#include "vantage/nbv/planner.hpp"

namespace vantage::nbv {
namespace {
using namespace testing;

struct PlannerFixture : ::testing::Test {
  sensor_model::SensorSpec spec = [] {
    sensor_model::SensorSpec s;
    s.width = s.height = 160;
    return s;
  }();
  sensor_model::RayTable rays{spec};
  Eigen::AlignedBox3d roi{Eigen::Vector3d(-0.3, -0.3, -0.05), Eigen::Vector3d(0.3, 0.3, 0.4)};
  map::GridSpec grid = [] {
    map::GridSpec g;
    g.origin_m = Eigen::Vector3d(-1.28, -1.28, -0.02);
    return g;
  }();
  map::ProbabilisticMap pmap{grid};
  TargetSet set{TargetSettings{}, roi};
  std::vector<Eigen::Vector3f> model;

  void SetUp() override {
    const auto img = scan(Eigen::Vector3d(-0.7, 0.05, 0.55), rays, 1);
    ASSERT_TRUE(set.add_scan(img, rays, img.T_world_sensor).has_value());
    model = hits(img, rays);
    map::ScanIntegrator integrator;
    ASSERT_TRUE(integrator.integrate(pmap, img).has_value());
  }
  PlannerSettings settings(Method m) const {
    PlannerSettings s;
    s.method = m;
    s.space.radii_m = {0.45, 0.6, 0.75};
    s.space.position_theta_cells = s.space.position_phi_cells = 24;
    s.space.orientation_theta_cells = s.space.orientation_phi_cells = 24;
    s.selection.top_k = 8;
    s.baseline.sample_count = 300;
    return s;
  }
  Eigen::Vector3d center() const { return Eigen::Vector3d(0, 0, 0.1); }
};

TEST_F(PlannerFixture, TargetConesPreferTheHiddenSideWithOverlap) {
  NbvPlanner planner(center(), spec, settings(Method::kPaper));
  planner.restrict_positions(Eigen::AlignedBox3d(Eigen::Vector3d(-2, -2, 0.05), Eigen::Vector3d(2, 2, 2)));
  PlanInput in{set.mutable_targets(), &pmap.occupancy(), model, 1, {}, {}};
  auto r = planner.plan(in);
  ASSERT_TRUE(r.has_value()) << r.error().message;
  ASSERT_EQ(r->candidates.size(), 8U);
  EXPECT_GT(r->search.occluded, 0U);
  for (std::size_t i = 0; i < r->candidates.size(); ++i) {
    const auto& c = r->candidates[i];
    if (i > 0) {
      EXPECT_LE(c.count, r->candidates[i - 1].count);
    }
    EXPECT_TRUE(c.roll_free);
    EXPECT_TRUE(c.overlap_ok);
    EXPECT_GE(c.overlap_fraction, planner.settings().overlap.min_fraction);
    EXPECT_LE(c.overlap_fraction, 1.0);
    EXPECT_NEAR((c.T_world_sensor.translation() - c.position_m).norm(), 0.0, 1e-12);
    EXPECT_NEAR((c.T_world_sensor.linear().col(2) - c.axis).norm(), 0.0, 1e-9);
    EXPECT_GT(c.position_m.z(), 0.05);
  }
  // the first scan came from -x: the unseen floor and face lie on the +x side
  EXPECT_GT(r->candidates.front().position_m.x(), 0.0);
  EXPECT_GT(r->candidates.front().count, set.size() / 10);
}

// Near the sensor only (a short motion reaches them): every candidate lies within the radius, the
// best of them still sees targets; a radius that holds no viewpoint gives none, with no error.
TEST_F(PlannerFixture, NearFilterKeepsOnlyViewpointsCloseToTheSensor) {
  const Eigen::Vector3d sensor(-0.7, 0.05, 0.55);
  for (const Method m : {Method::kPaper, Method::kRandom, Method::kVolumetric}) {
    NbvPlanner planner(center(), spec, settings(m));
    PlanInput in{set.mutable_targets(), &pmap.occupancy(), model, 1, {}, {}};
    in.near = NearFilter{sensor, 0.3};
    auto r = planner.plan(in);
    ASSERT_TRUE(r.has_value()) << r.error().message;
    ASSERT_FALSE(r->candidates.empty()) << to_string(m);
    for (const auto& c : r->candidates) EXPECT_LE((c.position_m - sensor).norm(), 0.3 + 1e-9) << to_string(m);
    if (m == Method::kPaper) { EXPECT_GT(r->candidates.front().count, 0U); }
    in.near = NearFilter{Eigen::Vector3d(5, 5, 5), 0.3};
    auto none = planner.plan(in);
    ASSERT_TRUE(none.has_value()) << none.error().message;
    EXPECT_TRUE(none->candidates.empty()) << to_string(m);
  }
}

// Per unit of motion: each candidate's score is its count times s / (s + d), d its distance from
// the sensor, and the list is in that order; the views come nearer the sensor than by count alone,
// and without the sensor's position the ranking is the paper's (count).
TEST_F(PlannerFixture, PerUnitOfMotionRanksByCountOverTheSensorsDistance) {
  const Eigen::Vector3d sensor(-0.7, 0.05, 0.55);
  PlannerSettings s = settings(Method::kPaper);
  s.selection.motion_scale_m = 0.3;
  NbvPlanner planner(center(), spec, s);
  PlanInput in{set.mutable_targets(), &pmap.occupancy(), model, 1, {}, {}};
  auto by_count = planner.plan(in);
  ASSERT_TRUE(by_count.has_value()) << by_count.error().message;
  ASSERT_EQ(by_count->candidates.size(), 8U);
  for (const auto& c : by_count->candidates) EXPECT_EQ(c.score, static_cast<double>(c.count));
  in.sensor_position_m = sensor;
  auto per_motion = planner.plan(in);
  ASSERT_TRUE(per_motion.has_value()) << per_motion.error().message;
  ASSERT_EQ(per_motion->candidates.size(), 8U);
  double mean_by_count = 0.0, mean_per_motion = 0.0;
  for (std::size_t i = 0; i < 8; ++i) {
    const auto& c = per_motion->candidates[i];
    const double d = (c.position_m - sensor).norm();
    EXPECT_NEAR(c.score, c.count * 0.3 / (0.3 + d), 1e-9);
    if (i > 0) { EXPECT_LE(c.score, per_motion->candidates[i - 1].score); }
    mean_per_motion += d / 8;
    mean_by_count += (by_count->candidates[i].position_m - sensor).norm() / 8;
  }
  EXPECT_LT(mean_per_motion, mean_by_count);
}

// No candidate from where the sensor's body would sit in a known obstacle (views 1-3 cm above the
// floor headed the chair's lists): every candidate of every method is farther than the clearance
// from each occupied voxel's cube, and the positions left out are exactly those an independent
// brute force over the occupied voxels finds too near.
TEST_F(PlannerFixture, NoCandidateWithinTheSensorClearanceOfOccupiedSpace) {
  const auto& occ = pmap.occupancy();
  std::vector<Eigen::Vector3d> occupied;  // voxel centres
  for (std::uint32_t i = 0; i < occ.states().size(); ++i)
    if (occ.at_index(i) == map::Occupancy::kOccupied) occupied.push_back(grid.center(grid.key(i)));
  ASSERT_GT(occupied.size(), 100U);
  const double half = 0.5 * grid.voxel_m;
  const auto distance_to_occupied = [&](const Eigen::Vector3d& p) {
    double best = 1e9;
    for (const auto& c : occupied) best = std::min(best, ((p - c).cwiseAbs().array() - half).max(0.0).matrix().norm());
    return best;
  };
  for (const Method m : {Method::kPaper, Method::kRandom, Method::kVolumetric}) {
    PlannerSettings st = settings(m);
    st.selection.top_k = 40;
    st.selection.sensor_clearance_m = 0.04;
    NbvPlanner planner(center(), spec, st);
    PlanInput in{set.mutable_targets(), &occ, model, 1, {}, {}};
    auto r = planner.plan(in);
    ASSERT_TRUE(r.has_value()) << r.error().message;
    ASSERT_FALSE(r->candidates.empty()) << to_string(m);
    for (const auto& c : r->candidates) EXPECT_GT(distance_to_occupied(c.position_m), 0.04) << to_string(m);
    std::size_t too_near = 0;
    for (std::uint32_t p = 0; p < planner.space().position_count(); ++p)
      too_near += planner.space().position_enabled(p) && distance_to_occupied(planner.space().position(p)) <= 0.04;
    EXPECT_GT(too_near, 0U);  // the floor's scanned voxels lie within reach of the spheres
    EXPECT_EQ(r->selection.blocked_positions, too_near) << to_string(m);
  }
}

TEST_F(PlannerFixture, ASecondRequestOnTheSameInputsReusesTheSearchWithTheSameAnswer) {
  // The coordinator's near-view request follows a full one on the same scan: the search is
  // reused (no normals estimated again), and the answer equals a fresh planner's.
  const Eigen::Vector3d sensor(-0.7, 0.05, 0.55);
  NbvPlanner planner(center(), spec, settings(Method::kPaper));
  PlanInput in{set.mutable_targets(), &pmap.occupancy(), model, 1, {}, {}};
  auto full = planner.plan(in);
  ASSERT_TRUE(full.has_value()) << full.error().message;
  EXPECT_GT(full->normals.pca + full->normals.fallback, 0U);
  in.near = NearFilter{sensor, 0.3};
  auto near = planner.plan(in);
  ASSERT_TRUE(near.has_value()) << near.error().message;
  EXPECT_EQ(near->normals_ms, 0.0);  // not estimated again
  EXPECT_EQ(near->search.occlusion_rays, full->search.occlusion_rays);
  NbvPlanner fresh(center(), spec, settings(Method::kPaper));
  auto want = fresh.plan(in);
  ASSERT_TRUE(want.has_value());
  ASSERT_FALSE(want->candidates.empty());
  ASSERT_EQ(near->candidates.size(), want->candidates.size());
  for (std::size_t i = 0; i < want->candidates.size(); ++i) {
    EXPECT_EQ(near->candidates[i].viewpoint, want->candidates[i].viewpoint);
    EXPECT_EQ(near->candidates[i].count, want->candidates[i].count);
  }
  // A changed model is a new search.
  in.model_points = in.model_points.first(in.model_points.size() - 1);
  auto changed = planner.plan(in);
  ASSERT_TRUE(changed.has_value());
  EXPECT_GT(changed->normals_ms, 0.0);
}

TEST_F(PlannerFixture, BaselinesAnswerInTheSameSpace) {
  NbvPlanner random(center(), spec, settings(Method::kRandom));
  PlanInput in{set.mutable_targets(), &pmap.occupancy(), model, 3, {}, {}};
  auto r = random.plan(in);
  ASSERT_TRUE(r.has_value());
  ASSERT_EQ(r->candidates.size(), 8U);
  for (const auto& c : r->candidates) {
    const double a = std::acos(std::clamp(c.axis.dot((center() - c.position_m).normalized()), -1.0, 1.0));
    EXPECT_LE(a, spec.fov_rad / 2 + 1e-9);
  }
  NbvPlanner gain(center(), spec, settings(Method::kVolumetric));
  auto g = gain.plan(in);
  ASSERT_TRUE(g.has_value()) << g.error().message;
  ASSERT_FALSE(g->candidates.empty());
  for (std::size_t i = 1; i < g->candidates.size(); ++i) EXPECT_LE(g->candidates[i].score, g->candidates[i - 1].score);
  EXPECT_GT(g->candidates.front().score, 0.0);
  // its samples are scored on the search's threads: one thread and four give the same answer
  PlannerSettings one = settings(Method::kVolumetric), four = one;
  one.search.threads = 1;
  four.search.threads = 4;
  auto g1 = NbvPlanner(center(), spec, one).plan(in);
  auto g4 = NbvPlanner(center(), spec, four).plan(in);
  ASSERT_TRUE(g1.has_value() && g4.has_value());
  ASSERT_EQ(g1->candidates.size(), g4->candidates.size());
  for (std::size_t i = 0; i < g1->candidates.size(); ++i) {
    EXPECT_EQ(g1->candidates[i].viewpoint, g4->candidates[i].viewpoint);
    EXPECT_EQ(g1->candidates[i].score, g4->candidates[i].score);
  }
  // the baselines report the paper's score too (targets seen), for side-by-side comparison;
  // none can beat the paper's best view
  PlannerSettings ps = settings(Method::kPaper);
  ps.selection.require_overlap = false;  // its first candidate is then the global maximum
  NbvPlanner paper(center(), spec, ps);
  auto p = paper.plan(in);
  ASSERT_TRUE(p.has_value());
  std::uint32_t best_baseline = 0;
  for (const auto& c : g->candidates) best_baseline = std::max(best_baseline, c.count);
  for (const auto& c : r->candidates) best_baseline = std::max(best_baseline, c.count);
  EXPECT_GT(best_baseline, 0U);
  EXPECT_LE(best_baseline, p->candidates.front().count);
  // no map: information gain refuses with a reason
  PlanInput no_map{set.mutable_targets(), nullptr, model, 3, {}, {}};
  auto bad = gain.plan(no_map);
  ASSERT_FALSE(bad.has_value());
  EXPECT_EQ(bad.error().code, ErrorCode::kInvalidArgument);
}

TEST_F(PlannerFixture, NonFiniteInputIsRejected) {
  NbvPlanner planner(center(), spec, settings(Method::kPaper));
  set.mutable_targets()[2].position_m.x() = std::numeric_limits<double>::infinity();
  PlanInput in{set.mutable_targets(), &pmap.occupancy(), model, 1, {}, {}};
  auto r = planner.plan(in);
  ASSERT_FALSE(r.has_value());
  EXPECT_NE(r.error().message.find("target 2"), std::string::npos);
  set.mutable_targets()[2].position_m.x() = 0.0;
  model[5].y() = std::numeric_limits<float>::quiet_NaN();
  EXPECT_FALSE(planner.plan(in).has_value());
}

// One set of names: each parses to its method and back; the old spellings are refused and the
// error names the accepted ones.
TEST(ViewMethods, EachNameIsItsMethodAndTheOldNamesAreRefused) {
  std::set<int> methods;
  for (const auto& [method, name] : kViewMethodNames) {
    EXPECT_EQ(parse_view_method(name), method) << name;
    EXPECT_EQ(to_string(method), name);
    EXPECT_EQ(view_method_problem(std::string(name)), "");
    methods.insert(static_cast<int>(method));
  }
  EXPECT_EQ(methods.size(), 3U);
  for (const std::string old : {"target_cones", "information_gain", "Paper", ""}) {
    const auto parsed = parse_view_method(old);
    ASSERT_FALSE(parsed.has_value()) << old;
    EXPECT_EQ(parsed.error().code, ErrorCode::kInvalidArgument);
    EXPECT_EQ(parsed.error().message, "unknown view method '" + old + "' (accepted: paper, volumetric, random)");
    EXPECT_EQ(view_method_problem(old), parsed.error().message);
  }
}

}  // namespace
}  // namespace vantage::nbv
