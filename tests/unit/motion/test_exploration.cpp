// Exploration: started where every modelling view lies behind unknown space, the C-space
// entropy exploration (scan, update, re-plan) reaches a modelling view within a bounded number
// of exploration scans, every motion executed by the simulated arm without collision. The budgets
// are read on a work clock (docs/deterministic.md) and OMPL is seeded: each request gets a fixed
// amount of work, so the outcome is the same on a loaded machine as on an idle one.
#include <gtest/gtest.h>

#include <cstdio>
#include <numbers>

#include "sim_harness.hpp"
#include "vantage/arm_sim/arm_simulator.hpp"

namespace vantage::motion::test {
namespace {

// Scans until a modelling view (two rings of 12 views `radius_m` from the ROI centre) opens up.
void reaches_a_modelling_view(const std::string& scene, double radius_m, int max_scans,
                              ExploreWeights weights = ExploreWeights::kViewsAndRoadmap) {
  seed_ompl(1);  // before the harness: its roadmap's nearest-neighbour structure draws from it
  const WorkClock clock(true);
  RoadmapSettings rs;
  rs.sample_count = 2000;
  PlannerSettings ps;
  ps.time_budget_s = 10.0;
  ps.explore_time_budget_s = 10.0;
  SimHarness h(scene, rs, ps, mapping::MappingSettings{}.seed_padding_m, clock);
  std::vector<geometry::TriangleMesh> meshes{h.scene.world.object.mesh_world};
  std::vector<std::string> names{h.scene.world.object.name};
  for (const auto& b : h.scene.world.obstacles) {
    meshes.push_back(b.mesh_world);
    names.push_back(b.name);
  }
  arm_sim::ArmSimSettings as;
  as.encoder.calibration_offset_rad = Joints::Zero();
  as.encoder.noise_sigma_rad = 0.0;
  arm_sim::ArmSimulator sim(h.arm, meshes, names, as, h.q_initial);

  // Modelling views of the object from all around.
  const Eigen::Vector3d c = h.scene.setup.roi.center_m;
  std::vector<ViewGoal> views;
  for (const double el : {std::numbers::pi / 6, std::numbers::pi / 3})
    for (int k = 0; k < 12; ++k) {
      const double az = 2.0 * std::numbers::pi * k / 12.0;
      const Eigen::Vector3d p = c + radius_m * Eigen::Vector3d(std::cos(az) * std::cos(el), std::sin(az) * std::cos(el), std::sin(el));
      views.push_back({geometry::look_along(p, c - p, 0.0), true});
    }

  h.scan_at(h.q_initial);
  Joints q = h.q_initial;
  // The views the first scan already opens are left out: the others lie behind unknown space.
  std::vector<ViewGoal> hidden;
  for (const auto& v : views)
    if (h.planner.plan_to_views(q, std::span<const ViewGoal>(&v, 1)).status != PlanStatus::kOk) hidden.push_back(v);
  std::printf("%zu of %zu views behind unknown space after the first scan\n", hidden.size(), views.size());
  ASSERT_GE(hidden.size(), views.size() * 3 / 4);
  views = hidden;
  // Every request densifies the roadmap and tries RRTConnect (randomised), so all of them together
  // can reach one that none reached alone: such a view is left out too, until none is reachable.
  Plan plan = h.planner.plan_to_views(q, views);
  while (plan.status == PlanStatus::kOk && views.size() > 1) {
    views.erase(views.begin() + static_cast<std::ptrdiff_t>(plan.view_index));
    plan = h.planner.plan_to_views(q, views);
  }
  ASSERT_GE(views.size(), hidden.size() / 2);
  ASSERT_NE(plan.status, PlanStatus::kOk) << "the views must start behind unknown space";
  const std::size_t nodes_after_first_scan = h.roadmap.stats().nodes;
  if (weights == ExploreWeights::kViewsOnly) {
    // without views nothing weighs: the roadmap's own unknown space does not count
    EXPECT_EQ(h.planner.plan_exploration(q, {}, 0.0, weights).status, PlanStatus::kNothingToExplore);
    EXPECT_EQ(h.planner.plan_exploration(q, {}, 0.0, ExploreWeights::kViewsAndRoadmap).status, PlanStatus::kOk);
  }
  int scans = 0;
  for (; scans < max_scans; ++scans) {
    const Plan e = h.planner.plan_exploration(q, views, 0.0, weights);
    ASSERT_EQ(e.status, PlanStatus::kOk) << e.reason;
    const JointTrajectory t = time_parametrize(e.path, h.arm.limits());
    arm_sim::Trajectory traj;
    for (std::size_t i = 0; i < t.positions_rad.size(); ++i)
      traj.points.push_back({t.positions_rad[i], Joints::Zero(), t.time_from_start_s[i]});
    const auto r = sim.execute(traj);
    ASSERT_EQ(r.outcome, arm_sim::MotionOutcome::kReached) << r.reason;
    q = e.path.back();
    h.scan_at(q);
    const auto st = h.roadmap.stats();
    std::printf("exploration scan %d: gain %.1f (%zu unknown items seen), %zu nodes, %zu waiting, update %.1f ms, "
                "planned in %.2f s, work %.2f s (%s)\n",
                scans + 1, e.gain, e.gain_items, st.nodes, st.waiting, h.last_update_s * 1e3, e.seconds, e.work_s,
                e.reason.c_str());
    plan = h.planner.plan_to_views(q, views);
    if (plan.status == PlanStatus::kOk) break;
  }
  // Known C-space must grow with the exploration scans (the criterion's purpose): by half at least
  // (measured 4x after two scans; a CI run where a view opened after one scan had under 2x). The
  // roadmap's nodes come from the requests' densifying in what the scans made known ...
  EXPECT_GT(h.roadmap.stats().nodes, nodes_after_first_scan * 3 / 2);
  // ... and a modelling view opens up within the bound.
  ASSERT_EQ(plan.status, PlanStatus::kOk) << "no modelling view after " << max_scans << " exploration scans: " << plan.reason;
  std::printf("modelling view %zu reached after %d exploration scans (%zu nodes, %zu after the first scan)\n", plan.view_index,
              scans + 1, h.roadmap.stats().nodes, nodes_after_first_scan);
  const JointTrajectory t = time_parametrize(plan.path, h.arm.limits());
  arm_sim::Trajectory traj;
  for (std::size_t i = 0; i < t.positions_rad.size(); ++i)
    traj.points.push_back({t.positions_rad[i], Joints::Zero(), t.time_from_start_s[i]});
  EXPECT_EQ(sim.execute(traj).outcome, arm_sim::MotionOutcome::kReached);
}

TEST(MotionExploration, ReachesAModellingViewBehindUnknownSpace) {
  reaches_a_modelling_view("bunny", 0.3, 8);  // 3 on the work clock (11 before the views were ranked nearest-to-free first)
}

TEST(MotionExploration, ReachesAModellingViewExploringForTheViewsOnly) {
  // what the coordinator asks for when modelling stalls short of better views
  reaches_a_modelling_view("bunny", 0.3, 8, ExploreWeights::kViewsOnly);
}

TEST(MotionExploration, ChairReachesAModellingViewBehindUnknownSpace) {
  // The large arm needs much more known space than the KR5: 47 scans on the work clock, in every run.
  reaches_a_modelling_view("chair", 0.6, 80);
}

}  // namespace
}  // namespace vantage::motion::test
