// Deterministic mode: budgets read on a work clock buy a fixed amount of work, so one sequence of
// scans and requests gives the same plans, bit for bit, on one thread or two and with the cores
// busy, while the budgets still cut work short (docs/deterministic.md).
#include <gtest/gtest.h>

#include <atomic>
#include <cstdio>
#include <cstring>
#include <numbers>
#include <thread>
#include <vector>

#include "sim_harness.hpp"

namespace vantage::motion::test {
namespace {

struct Outcome {
  std::vector<PlanStatus> statuses;
  std::vector<std::vector<Joints>> paths;
  std::vector<std::size_t> view_index;
  std::vector<RoadmapStats> roadmap;
  std::vector<double> work_s;      // each request's work (Plan::work_s)
  std::size_t cut_short = 0;       // candidates the budget left, and checks updates left for later
  std::size_t requests = 0;
  double clock_s = 0.0;            // the work clock at the end
};

bool same_bits(const Joints& a, const Joints& b) { return std::memcmp(a.data(), b.data(), sizeof(double) * 6) == 0; }

// Scans, plans to a ring of views (exploring when none is reachable), works while "moving" and
// scans again where the plan ends, with budgets small enough to bind.
Outcome run(std::size_t threads, bool loaded) {
  seed_ompl(11);  // before the harness: its roadmap's nearest-neighbour structure draws from it
  const WorkClock clock(true);
  RoadmapSettings rs;
  rs.sample_count = 1500;
  rs.update_budget_s = 0.02;
  rs.threads = threads;
  PlannerSettings ps;
  ps.threads = threads;
  ps.time_budget_s = 0.05;
  ps.explore_time_budget_s = 0.15;

  // Busy loops on every core while the run goes on: the wall clock would give less work.
  std::atomic<bool> stop{false};
  std::vector<std::jthread> load;
  if (loaded)
    for (int i = 0; i < 2; ++i)
      load.emplace_back([&stop] {
        volatile double x = 1.0;
        while (!stop.load(std::memory_order_relaxed)) x = x * 1.0000001 + 1e-9;
      });

  SimHarness h("bunny", rs, ps, mapping::MappingSettings{}.seed_padding_m, clock);
  const Eigen::Vector3d c = h.scene.setup.roi.center_m;
  std::vector<ViewGoal> views;
  for (const double el : {std::numbers::pi / 6, std::numbers::pi / 3})
    for (int k = 0; k < 12; ++k) {
      const double az = 2.0 * std::numbers::pi * k / 12.0;
      const Eigen::Vector3d p = c + 0.4 * Eigen::Vector3d(std::cos(az) * std::cos(el), std::sin(az) * std::cos(el), std::sin(el));
      views.push_back({geometry::look_along(p, c - p, 0.0), true});
    }
  Outcome out;
  const auto record = [&](const Plan& p) {
    ++out.requests;
    out.statuses.push_back(p.status);
    out.paths.push_back(p.path);
    out.view_index.push_back(p.view_index);
    out.work_s.push_back(p.work_s);
    for (const auto& cand : p.candidates) out.cut_short += cand.status == PlanStatus::kTimeout;
  };
  const auto after = [&](double s) { return clock.now() + WorkClock::seconds(s); };
  h.scan_at(h.q_initial);
  out.cut_short += h.last_update.edges_deferred + h.last_update.samples_deferred;
  Joints q = h.q_initial;
  for (int step = 0; step < 5; ++step) {
    Plan plan = h.planner.plan_to_views(q, views);
    record(plan);
    if (plan.status != PlanStatus::kOk) {
      plan = h.planner.plan_exploration(q, views);
      record(plan);
    }
    if (plan.status != PlanStatus::kOk) break;
    // What the motion service does while the arm moves.
    h.planner.connect_goals(plan.path.back(), plan.unreached_goals, after(0.05));
    if (plan.exploration) h.planner.prepare_exploration_from(plan.path.back(), after(0.03));
    h.roadmap.work_deferred(after(0.02));
    if (plan.status == PlanStatus::kOk && !plan.exploration) views.erase(views.begin() + static_cast<std::ptrdiff_t>(plan.view_index));
    q = plan.path.back();
    h.scan_at(q);
    out.cut_short += h.last_update.edges_deferred + h.last_update.samples_deferred;
    out.roadmap.push_back(h.roadmap.stats());
  }
  stop = true;
  out.clock_s = std::chrono::duration<double>(clock.now().time_since_epoch()).count();
  return out;
}

TEST(MotionDeterminism, SamePlansOnOneThreadOrTwoAndUnderLoad) {
  const Outcome a = run(2, false);
  const Outcome b = run(1, true);
  std::printf("%zu requests, %zu candidates or checks cut short by the budgets, %.3f s on the work clock\n", a.requests,
              a.cut_short, a.clock_s);
  // The budgets bound (else this would show nothing about them) and something was planned.
  EXPECT_GT(a.cut_short, 0u);
  ASSERT_GE(a.requests, 3u);
  EXPECT_TRUE(std::any_of(a.statuses.begin(), a.statuses.end(), [](PlanStatus s) { return s == PlanStatus::kOk; }));

  ASSERT_EQ(a.requests, b.requests);
  EXPECT_EQ(a.cut_short, b.cut_short);
  EXPECT_EQ(a.clock_s, b.clock_s);
  for (std::size_t i = 0; i < a.requests; ++i) {
    EXPECT_EQ(a.statuses[i], b.statuses[i]) << "request " << i;
    EXPECT_EQ(a.view_index[i], b.view_index[i]) << "request " << i;
    EXPECT_EQ(a.work_s[i], b.work_s[i]) << "request " << i;
    ASSERT_EQ(a.paths[i].size(), b.paths[i].size()) << "request " << i;
    for (std::size_t k = 0; k < a.paths[i].size(); ++k)
      EXPECT_TRUE(same_bits(a.paths[i][k], b.paths[i][k])) << "request " << i << " point " << k;
  }
  ASSERT_EQ(a.roadmap.size(), b.roadmap.size());
  for (std::size_t i = 0; i < a.roadmap.size(); ++i) {
    EXPECT_EQ(a.roadmap[i].samples, b.roadmap[i].samples) << "scan " << i + 2;
    EXPECT_EQ(a.roadmap[i].nodes, b.roadmap[i].nodes) << "scan " << i + 2;
    EXPECT_EQ(a.roadmap[i].free_edges, b.roadmap[i].free_edges) << "scan " << i + 2;
    EXPECT_EQ(a.roadmap[i].waiting_edges, b.roadmap[i].waiting_edges) << "scan " << i + 2;
    EXPECT_EQ(a.roadmap[i].components, b.roadmap[i].components) << "scan " << i + 2;
  }
}

}  // namespace
}  // namespace vantage::motion::test
