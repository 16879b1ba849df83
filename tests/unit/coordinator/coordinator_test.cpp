#include <gtest/gtest.h>

#include <deque>
#include <optional>

#include "vantage/coordinator/coordinator.hpp"

using namespace vantage;
using namespace vantage::coordinator;

namespace {

// A scripted pipeline: each call pops the next scripted answer (the state machine is under test,
// not the services).
class ScriptedPipeline : public Pipeline {
 public:
  std::deque<ViewPlan> views;
  std::deque<ViewPlan> near_views;  // answers to requests for views near the sensor (none: empty)
  int near_requests = 0;
  std::deque<Expected<MotionPlan>> model_plans;
  std::deque<Expected<MotionPlan>> explore_plans;
  std::deque<MotionOutcome> motions;
  int scans = 0, scan_timeouts = 0, explore_calls = 0;
  std::vector<std::size_t> candidates_offered;  // per plan_to_views call
  std::vector<double> plan_budgets_s;           // per plan_to_views call
  std::vector<Joints> plan_starts;              // per plan_to_views call
  int views_unavailable = 0;                    // plan_views calls answered "version unavailable" first
  std::vector<double> explore_budgets_s;        // per plan_exploration call
  std::vector<std::size_t> explore_offered;     // per plan_exploration call: candidates given
  std::vector<ExploreWeights> explore_weights;  // per plan_exploration call
  double registration_s = 0.0, nbv_s = 0.0;     // what each scan's registration and view plan report
  std::uint64_t model_frozen_after = 0;         // > 0: the model stops at this version (scans fuse nothing)
  bool stop = false;

  Expected<Joints> joints(Seconds) override { return Joints::Zero(); }
  Expected<ScanOutcome> scan(std::uint64_t sequence, Seconds) override {
    if (scan_timeouts > 0) {
      --scan_timeouts;
      return fail(ErrorCode::kTimeout, "no range image");
    }
    ++scans;
    ScanOutcome out;
    out.sequence = sequence;
    out.map_version = sequence;
    out.registered = model_frozen_after == 0 || sequence <= model_frozen_after;
    out.model_version = model_frozen_after == 0 ? sequence : std::min(sequence, model_frozen_after);  // one fusion a scan
    out.registration_s = registration_s;
    return out;
  }
  Expected<ViewPlan> plan_views(const ScanOutcome&, int, double near_radius_m, Seconds) override {
    if (views_unavailable > 0) {
      --views_unavailable;
      return fail(ErrorCode::kVersionMismatch, "nbv: scan 2 (model version 2) not turned into targets yet");
    }
    if (near_radius_m > 0.0) {  // views near the sensor: scripted separately
      ++near_requests;
      if (near_views.empty()) return ViewPlan{};
      auto v = near_views.front();
      near_views.pop_front();
      return v;
    }
    if (views.empty()) return fail(ErrorCode::kFailed, "script ran out of views");
    auto v = views.front();
    views.pop_front();
    v.nbv_s = nbv_s;
    return v;
  }
  Expected<MotionPlan> plan_to_views(const Joints& start, const std::vector<ViewCandidate>& c, std::uint64_t,
                                     Seconds budget) override {
    plan_starts.push_back(start);
    candidates_offered.push_back(c.size());
    plan_budgets_s.push_back(budget.count());
    if (c.empty()) return fail(ErrorCode::kFailed, "no candidates");
    auto p = model_plans.front();
    model_plans.pop_front();
    return p;
  }
  Expected<MotionPlan> plan_exploration(const Joints&, const std::vector<ViewCandidate>& c, std::uint64_t,
                                        Seconds budget, ExploreWeights weights) override {
    ++explore_calls;
    explore_budgets_s.push_back(budget.count());
    explore_offered.push_back(c.size());
    explore_weights.push_back(weights);
    auto p = explore_plans.front();
    explore_plans.pop_front();
    return p;
  }
  Expected<MotionOutcome> execute(const Trajectory&, Seconds) override {
    auto m = motions.front();
    motions.pop_front();
    return m;
  }
  bool stop_requested() const override { return stop; }
};

// Each plan's candidate is a new view (0.1 m from the last) unless `pose` is given.
ViewPlan view_plan(int targets, double coverage, std::optional<geometry::Pose> pose = std::nullopt) {
  static int made = 0;
  ViewPlan v;
  v.targets = targets;
  v.coverage_estimate = coverage;
  geometry::Pose T = geometry::Pose::Identity();
  T.translation().x() = 0.1 * made++;
  v.candidates.push_back({pose.value_or(T), 10, 0.5});
  return v;
}
MotionPlan ok_plan() {
  MotionPlan p;
  p.status = PlanStatus::kOk;
  p.chosen_candidate = 0;
  p.trajectory.points = {Joints::Zero(), Joints{0.1, 0, 0, 0, 0, 0}};
  p.trajectory.time_from_start_s = {0.0, 1.0};
  p.joint_path_rad = 0.1;
  return p;
}
MotionOutcome reached() {
  MotionOutcome m;
  m.reached = true;
  return m;
}

}  // namespace

// A motion cut short (an arm_sim killed mid-trajectory answers it as interrupted when it is back)
// leaves the arm between start and goal: the next plan starts from the joints it measures there,
// and the run goes on.
TEST(Coordinator, AfterAnInterruptedMotionTheNextPlanStartsWhereTheArmStopped) {
  ScriptedPipeline p;
  p.views = {view_plan(50, 0.3), view_plan(40, 0.4), view_plan(0, 0.9)};
  p.model_plans = {ok_plan(), ok_plan()};
  MotionOutcome interrupted;
  interrupted.reached = false;
  interrupted.reason = "interrupted: vantage_arm_sim was started again during this trajectory";
  interrupted.final_joints = Joints{0.04, 0, 0, 0, 0, 0};
  p.motions = {interrupted, reached()};
  Coordinator c(p, {});
  const RunRecord run = c.run();
  EXPECT_EQ(run.termination, "no target points left");
  ASSERT_EQ(p.plan_starts.size(), 2U);
  EXPECT_EQ(p.plan_starts[1], interrupted.final_joints);
  EXPECT_NE(run.iterations.at(0).note.find("motion rejected: interrupted"), std::string::npos) << run.iterations.at(0).note;
}

// An nbv started again never got the scan taken while it was down: the iteration says so and the
// next one scans again from where the arm is; the run goes on.
TEST(Coordinator, AScanTheNbvNeverGotIsTakenAgain) {
  ScriptedPipeline p;
  p.views_unavailable = 1;
  p.views = {view_plan(50, 0.3), view_plan(0, 0.9)};
  p.model_plans = {ok_plan()};
  p.motions = {reached()};
  Coordinator c(p, {});
  const RunRecord run = c.run();
  EXPECT_EQ(run.termination, "no target points left");
  EXPECT_FALSE(run.aborted);
  ASSERT_EQ(run.iterations.size(), 3U);
  EXPECT_EQ(p.scans, 3);
  EXPECT_NE(run.iterations[0].note.find("scanning again"), std::string::npos) << run.iterations[0].note;
  EXPECT_FALSE(run.iterations[0].moved);
}

// A coordinator started again (kill -9, then the launcher's --continue) goes on from the
// iterations the one before it recorded: their numbers go on, its scans are numbered from the
// sequence it is given, a view taken before it died is not taken again, and the run's totals are
// counted from the records (the saved ones of an unfinished run are not kept up to date).
TEST(Coordinator, AStartedAgainCoordinatorGoesOnFromTheIterationsRecorded) {
  geometry::Pose taken = geometry::Pose::Identity();
  taken.translation() = Eigen::Vector3d(0.3, 0.2, 0.5);
  ScriptedPipeline first;
  first.model_frozen_after = 1;  // scan 2 is refused by registration
  first.views = {view_plan(50, 0.3, taken), view_plan(40, 0.4), view_plan(30, 0.5)};
  first.model_plans = {ok_plan(), ok_plan(), ok_plan()};
  first.motions = {reached(), reached(), reached()};
  Resume resume;
  Coordinator(first, {}, [&](const IterationRecord& r) {
    resume.done.iterations.push_back(r);  // what run.json holds after each iteration
    if (resume.done.iterations.size() == 2) first.stop = true;  // it dies here
  }).run();
  ASSERT_EQ(resume.done.iterations.size(), 2U);
  ASSERT_TRUE(resume.done.termination.empty());
  resume.next_scan_sequence = 4;  // scan 3 may have been taken as it died

  ScriptedPipeline second;
  second.views = {view_plan(50, 0.5, taken), view_plan(0, 0.9)};  // the view it took is offered again
  second.explore_plans = {ok_plan()};
  second.motions = {reached()};
  const RunRecord run = Coordinator(second, {}).run(resume);
  EXPECT_EQ(run.termination, "no target points left");
  EXPECT_FALSE(run.aborted);
  ASSERT_EQ(run.iterations.size(), 4U);
  EXPECT_EQ(second.scans, 2);
  EXPECT_EQ(run.iterations[2].iteration, 3);
  EXPECT_EQ(run.iterations[3].iteration, 4);
  EXPECT_EQ(run.iterations[2].scan_sequence, 4U);
  EXPECT_EQ(run.iterations[3].scan_sequence, 5U);
  EXPECT_NE(run.iterations[2].note.find("started again after iteration 2"), std::string::npos) << run.iterations[2].note;
  EXPECT_EQ(run.iterations[3].note.find("started again"), std::string::npos) << run.iterations[3].note;
  // Its only candidate was the view taken before the restart: dropped, so it explored instead.
  EXPECT_TRUE(second.candidates_offered.empty());
  EXPECT_EQ(second.explore_calls, 1);
  EXPECT_EQ(run.iterations[2].phase, Phase::kExploration);
  EXPECT_EQ(run.exploration_views, 1);
  EXPECT_EQ(run.registration_failures, 1);  // scan 2's, before the restart
}

// A coordinator that died after its run had ended (its record has a termination) scans no more.
TEST(Coordinator, ARunThatHadEndedIsNotGoneOn) {
  Resume resume;
  resume.done.iterations.resize(3);
  resume.done.termination = "view budget of 3 reached";
  ScriptedPipeline p;
  const RunRecord run = Coordinator(p, {}).run(resume);
  EXPECT_EQ(p.scans, 0);
  EXPECT_EQ(run.termination, "view budget of 3 reached");
  EXPECT_EQ(run.iterations.size(), 3U);
}

// The transition table, whole: every state's events and where they lead; a pair the table lacks
// (a step returning what its state never does) ends the run instead of looping.
TEST(Coordinator, TransitionTableLeadsEveryStepWhereAlgorithmTwoGoes) {
  using E = StepEvent;
  EXPECT_EQ(next_state(State::kScan, E::kOk), State::kPlanViews);
  EXPECT_EQ(next_state(State::kScan, E::kEnd), State::kDone);
  EXPECT_EQ(next_state(State::kPlanViews, E::kOk), State::kPlanModelling);
  EXPECT_EQ(next_state(State::kPlanViews, E::kRetry), State::kScan);
  EXPECT_EQ(next_state(State::kPlanViews, E::kEnd), State::kDone);
  EXPECT_EQ(next_state(State::kPlanModelling, E::kOk), State::kMove);
  EXPECT_EQ(next_state(State::kPlanModelling, E::kNoModellingView), State::kPlanExploration);
  EXPECT_EQ(next_state(State::kPlanExploration, E::kOk), State::kMove);
  EXPECT_EQ(next_state(State::kPlanExploration, E::kRetry), State::kScan);
  EXPECT_EQ(next_state(State::kPlanExploration, E::kEnd), State::kDone);
  EXPECT_EQ(next_state(State::kMove, E::kOk), State::kScan);
  EXPECT_EQ(next_state(State::kMove, E::kRetry), State::kScan);
  EXPECT_EQ(next_state(State::kMove, E::kEnd), State::kDone);
  EXPECT_EQ(next_state(State::kScan, E::kNoModellingView), State::kDone);
  EXPECT_EQ(next_state(State::kPlanViews, E::kNoModellingView), State::kDone);
  for (const E e : {E::kOk, E::kNoModellingView, E::kRetry, E::kEnd}) EXPECT_EQ(next_state(State::kDone, e), State::kDone);
}

TEST(Coordinator, StopsWhenNoTargetsAreLeft) {
  ScriptedPipeline p;
  p.views = {view_plan(50, 0.3), view_plan(20, 0.6), view_plan(0, 0.9)};
  p.model_plans = {ok_plan(), ok_plan()};
  p.motions = {reached(), reached()};
  Coordinator c(p, {});
  const RunRecord run = c.run();
  EXPECT_EQ(run.termination, "no target points left");
  EXPECT_FALSE(run.aborted);
  EXPECT_EQ(run.iterations.size(), 3u);
  EXPECT_EQ(p.scans, 3);
  EXPECT_TRUE(run.iterations[0].moved);
  EXPECT_FALSE(run.iterations[2].moved);
  EXPECT_EQ(c.state(), State::kDone);
}

TEST(Coordinator, ExploresWhenNoModellingViewIsReachable) {
  ScriptedPipeline p;
  p.views = {view_plan(50, 0.3), view_plan(40, 0.5), view_plan(0, 0.9)};
  MotionPlan unreachable;
  unreachable.status = PlanStatus::kUnreachable;
  unreachable.reason = "goal component not connected";
  p.model_plans = {unreachable, ok_plan()};
  p.explore_plans = {ok_plan()};
  p.motions = {reached(), reached()};
  const RunRecord run = Coordinator(p, {}).run();
  EXPECT_EQ(p.explore_calls, 1);
  EXPECT_EQ(p.explore_weights, (std::vector<ExploreWeights>{ExploreWeights::kViewsAndRoadmap}));
  EXPECT_EQ(run.exploration_views, 1);
  EXPECT_EQ(run.iterations[0].phase, Phase::kExploration);
  EXPECT_NE(run.iterations[0].note.find("goal component not connected"), std::string::npos);
  EXPECT_EQ(run.iterations[1].phase, Phase::kModelling);
}

// None of the best views is reachable, one near the sensor is: it is taken as a modelling view,
// before any exploration.
TEST(Coordinator, TriesViewsNearTheSensorBeforeExploring) {
  ScriptedPipeline p;
  p.views = {view_plan(50, 0.3), view_plan(0, 0.9)};
  p.near_views = {view_plan(50, 0.3)};
  const geometry::Pose near_view = p.near_views.front().candidates.front().T_world_sensor;
  MotionPlan unreachable;
  unreachable.status = PlanStatus::kUnreachable;
  p.model_plans = {unreachable, ok_plan()};
  p.motions = {reached()};
  const RunRecord run = Coordinator(p, {}).run();
  EXPECT_EQ(p.near_requests, 1);
  EXPECT_EQ(p.explore_calls, 0);
  EXPECT_EQ(run.exploration_views, 0);
  ASSERT_GE(run.iterations.size(), 1u);
  EXPECT_EQ(run.iterations[0].phase, Phase::kModelling);
  EXPECT_TRUE(run.iterations[0].T_world_view.isApprox(near_view));
  EXPECT_NE(run.iterations[0].note.find("best views unreachable: a view within 0.25 m"), std::string::npos)
      << run.iterations[0].note;
  // Nothing spent yet: the best views get the budget less the exploration's reserve, the
  // second-choice request its own, smaller budget.
  const CoordinatorSettings defaults;
  ASSERT_EQ(p.plan_budgets_s.size(), 2u);
  EXPECT_DOUBLE_EQ(p.plan_budgets_s[0], defaults.compute_budget_s - defaults.budget_margin_s - defaults.explore_reserve_s);
  EXPECT_DOUBLE_EQ(p.plan_budgets_s[1], defaults.near_plan_budget_s);
  // Off: straight to exploration.
  ScriptedPipeline q;
  q.views = {view_plan(50, 0.3), view_plan(0, 0.9)};
  q.near_views = {view_plan(50, 0.3)};
  q.model_plans = {unreachable};
  q.explore_plans = {ok_plan()};
  q.motions = {reached()};
  CoordinatorSettings off;
  off.near_radius_m = 0.0;
  EXPECT_EQ(Coordinator(q, off).run().exploration_views, 1);
  EXPECT_EQ(q.near_requests, 0);
}

// The iteration's compute budget is shared out: each motion request gets what the stages before
// it left (the modelling ones keeping the exploration's reserve), and the second-choice request is
// skipped when nothing would be left for it.
TEST(Coordinator, SharesTheIterationsComputeBudgetAmongItsPlanRequests) {
  ScriptedPipeline p;
  p.registration_s = 0.1;
  p.nbv_s = 0.2;
  p.views = {view_plan(50, 0.3), view_plan(0, 0.9)};
  p.near_views = {view_plan(50, 0.3)};
  MotionPlan unreachable;
  unreachable.status = PlanStatus::kUnreachable;
  unreachable.path_search_s = 0.2;
  unreachable.roadmap_update_s = 0.05;
  p.model_plans = {unreachable};
  p.explore_plans = {ok_plan()};
  p.motions = {reached()};
  const CoordinatorSettings s;  // 1 s, 0.45 s kept for exploring, at least 0.1 s a request
  const RunRecord run = Coordinator(p, s).run();
  ASSERT_EQ(p.plan_budgets_s.size(), 1u);
  EXPECT_NEAR(p.plan_budgets_s[0], s.compute_budget_s - s.budget_margin_s - 0.3 - s.explore_reserve_s, 1e-12);  // registration and NBV spent 0.3 s
  EXPECT_EQ(p.near_requests, 0);  // 0.55 s spent: 0.4 s left after the margin, less than the reserve
  ASSERT_EQ(p.explore_budgets_s.size(), 1u);
  EXPECT_NEAR(p.explore_budgets_s[0], s.compute_budget_s - s.budget_margin_s - 0.3 - 0.2 - 0.05, 1e-12);
  ASSERT_GE(run.iterations.size(), 1u);
  EXPECT_EQ(run.iterations[0].phase, Phase::kExploration);
  EXPECT_NE(run.iterations[0].note.find("no budget left for views within"), std::string::npos) << run.iterations[0].note;

  // Stages that spent the whole budget still leave each request its minimum.
  ScriptedPipeline q;
  q.registration_s = 0.9;
  q.nbv_s = 0.3;
  q.views = {view_plan(50, 0.3), view_plan(0, 0.9)};
  q.model_plans = {unreachable};
  q.explore_plans = {ok_plan()};
  q.motions = {reached()};
  (void)Coordinator(q, s).run();
  ASSERT_EQ(q.plan_budgets_s.size(), 1u);
  EXPECT_DOUBLE_EQ(q.plan_budgets_s[0], s.min_plan_budget_s);
  ASSERT_EQ(q.explore_budgets_s.size(), 1u);
  EXPECT_DOUBLE_EQ(q.explore_budgets_s[0], s.min_plan_budget_s);

  // An exploration out of time is retried once over the budget rather than losing the iteration.
  ScriptedPipeline t;
  t.views = {view_plan(50, 0.3), view_plan(0, 0.9)};
  t.model_plans = {unreachable};
  MotionPlan out_of_time;
  out_of_time.status = PlanStatus::kTimeout;
  t.explore_plans = {out_of_time, ok_plan()};
  t.motions = {reached()};
  const RunRecord retried = Coordinator(t, s).run();
  ASSERT_EQ(t.explore_budgets_s.size(), 2u);
  EXPECT_EQ(t.explore_budgets_s[1], s.plan_timeout_s);
  ASSERT_GE(retried.iterations.size(), 1u);
  EXPECT_TRUE(retried.iterations[0].moved);
  EXPECT_NE(retried.iterations[0].note.find("exploration retried over the budget"), std::string::npos);

  // No budget: every request gets the full timeout (the planner's own budget applies).
  ScriptedPipeline r;
  r.registration_s = 0.9;
  r.views = {view_plan(50, 0.3), view_plan(0, 0.9)};
  r.model_plans = {unreachable};
  r.explore_plans = {ok_plan()};
  r.motions = {reached()};
  CoordinatorSettings off = s;
  off.compute_budget_s = 0.0;
  (void)Coordinator(r, off).run();
  ASSERT_EQ(r.plan_budgets_s.size(), 1u);
  EXPECT_EQ(r.plan_budgets_s[0], off.plan_timeout_s);
  EXPECT_EQ(r.explore_budgets_s.at(0), off.plan_timeout_s);
}

// Deterministic mode: the budget is shared out from fixed figures: the stages before the motion
// requests count deterministic_stages_s whatever they took, each request the work its planner
// reports, so that the measured times change no request.
TEST(Coordinator, DeterministicModeSharesTheBudgetOutFromFixedFigures) {
  CoordinatorSettings s;
  s.deterministic = true;
  MotionPlan unreachable;
  unreachable.status = PlanStatus::kUnreachable;
  unreachable.work_s = 0.05;
  const auto run_with = [&](double registration_s, double nbv_s, double path_search_s) {
    ScriptedPipeline p;
    p.registration_s = registration_s;
    p.nbv_s = nbv_s;
    p.views = {view_plan(50, 0.3), view_plan(0, 0.9)};
    p.near_views = {view_plan(50, 0.3)};
    MotionPlan first = unreachable;
    first.path_search_s = path_search_s;
    p.model_plans = {first, unreachable};
    p.explore_plans = {ok_plan()};
    p.motions = {reached()};
    (void)Coordinator(p, s).run();
    return p;
  };
  const ScriptedPipeline fast = run_with(0.01, 0.01, 0.01);
  const ScriptedPipeline slow = run_with(0.6, 0.5, 0.9);  // measured times that would leave nothing
  for (const ScriptedPipeline* p : {&fast, &slow}) {
    ASSERT_EQ(p->plan_budgets_s.size(), 2u);  // the near-view request too: 0.05 s of work left room for it
    EXPECT_NEAR(p->plan_budgets_s[0], s.compute_budget_s - s.budget_margin_s - s.deterministic_stages_s - s.explore_reserve_s,
                1e-12);
    EXPECT_EQ(p->near_requests, 1);
    ASSERT_EQ(p->explore_budgets_s.size(), 1u);
    EXPECT_NEAR(p->explore_budgets_s[0], s.compute_budget_s - s.budget_margin_s - s.deterministic_stages_s - 0.05 - 0.05, 1e-12);
  }
  EXPECT_EQ(fast.plan_budgets_s, slow.plan_budgets_s);
  EXPECT_EQ(fast.explore_budgets_s, slow.explore_budgets_s);
}

// A view the arm reached is not offered again (the planner would propose it over and over when
// the scan from it did not remove its targets); the run explores instead.
TEST(Coordinator, DoesNotRetakeAView) {
  ScriptedPipeline p;
  geometry::Pose same = geometry::Pose::Identity();
  same.translation() = Eigen::Vector3d(0.3, 0.2, 0.5);
  geometry::Pose turned = same;
  turned.linear() = Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitX()).toRotationMatrix();
  p.views = {view_plan(50, 0.3, same), view_plan(50, 0.4, same), view_plan(50, 0.5, turned), view_plan(0, 0.9)};
  p.model_plans = {ok_plan(), ok_plan()};
  p.explore_plans = {ok_plan()};
  p.motions = {reached(), reached(), reached()};
  const RunRecord run = Coordinator(p, {}).run();
  // The second plan's only candidate (the same place, looking the same way) is dropped, so only
  // exploration is asked; the third (the same place, looking elsewhere) is a new view.
  ASSERT_EQ(p.candidates_offered.size(), 2u);
  EXPECT_EQ(p.candidates_offered[0], 1u);
  EXPECT_EQ(p.candidates_offered[1], 1u);
  EXPECT_EQ(p.explore_calls, 1);
  EXPECT_EQ(run.iterations[1].phase, Phase::kExploration);
}

// A view the motion planner found infeasible (every goal collides) is not offered again.
TEST(Coordinator, DropsInfeasibleViews) {
  ScriptedPipeline p;
  geometry::Pose blocked = geometry::Pose::Identity();
  blocked.translation() = Eigen::Vector3d(0.5, -0.2, 0.4);
  p.views = {view_plan(50, 0.3, blocked), view_plan(50, 0.3, blocked), view_plan(0, 0.9)};
  MotionPlan collides;
  collides.status = PlanStatus::kGoalsInCollision;
  collides.infeasible_candidates = {0};
  p.model_plans = {collides};
  p.explore_plans = {ok_plan(), ok_plan()};
  p.motions = {reached(), reached()};
  const RunRecord run = Coordinator(p, {}).run();
  ASSERT_EQ(p.candidates_offered.size(), 1u);  // the second iteration had nothing left to offer
  EXPECT_EQ(p.explore_calls, 2);
  EXPECT_EQ(run.exploration_views, 2);
}

// A run in which every view is a reachable modelling view, with these NBV plans in turn.
RunRecord modelling_run(const std::vector<ViewPlan>& views, const CoordinatorSettings& settings) {
  ScriptedPipeline p;
  p.views.assign(views.begin(), views.end());
  for (std::size_t i = 0; i < views.size(); ++i) {
    p.model_plans.push_back(ok_plan());
    p.motions.push_back(reached());
  }
  return Coordinator(p, settings).run();
}

// Modelling stalls (the estimate flat over stall_views modelling views) while the reachable
// view is far down the list: the iteration explores towards the better ones instead, every other
// iteration at most; an exploration that fails leaves the modelling view, and a reachable view
// among the first stall_min_rank is taken as it is.
TEST(Coordinator, ExploresTowardsBetterViewsWhenModellingStalls) {
  CoordinatorSettings s;
  s.stall_views = 2;
  s.stall_gain = 0.01;
  s.stall_min_rank = 5;
  const auto eight_views = [](int targets, double coverage) {
    ViewPlan v = view_plan(targets, coverage);
    for (int k = 1; k < 8; ++k) {
      geometry::Pose T = v.candidates.front().T_world_sensor;
      T.translation().y() = 0.1 * k;
      v.candidates.push_back({T, 10 - k, 0.5});
    }
    return v;
  };
  const auto chosen = [](int rank) {
    MotionPlan m = ok_plan();
    m.chosen_candidate = rank;
    return m;
  };
  MotionPlan no_view;
  no_view.status = PlanStatus::kNothingToExplore;
  {
    ScriptedPipeline p;
    for (const double e : {0.3, 0.5, 0.5, 0.5, 0.5, 0.5}) p.views.push_back(eight_views(30, e));
    p.views.push_back(eight_views(0, 0.5));
    for (int i = 0; i < 6; ++i) {
      p.model_plans.push_back(chosen(7));
      p.motions.push_back(reached());
    }
    p.explore_plans = {ok_plan(), ok_plan()};
    const RunRecord run = Coordinator(p, s).run();
    ASSERT_EQ(run.iterations.size(), 7u);
    // Estimates .3 .5 .5 | .5: flat over the 3rd and 4th modelling scans -> explore; the 5th
    // follows an exploration -> model; the 6th is flat again over modelling scans 4 and 6.
    const std::vector<Phase> expect = {Phase::kModelling, Phase::kModelling, Phase::kModelling, Phase::kExploration,
                                       Phase::kModelling, Phase::kExploration};
    for (std::size_t i = 0; i < expect.size(); ++i) EXPECT_EQ(run.iterations[i].phase, expect[i]) << "iteration " << i + 1;
    EXPECT_EQ(p.explore_calls, 2);
    EXPECT_EQ(run.exploration_views, 2);
    EXPECT_NE(run.iterations[3].note.find("modelling stalled"), std::string::npos) << run.iterations[3].note;
    // towards the 7 views ahead of the reachable one, and only what holds them back
    EXPECT_EQ(p.explore_offered, (std::vector<std::size_t>{7, 7}));
    EXPECT_EQ(p.explore_weights, (std::vector<ExploreWeights>{ExploreWeights::kViewsOnly, ExploreWeights::kViewsOnly}));
  }
  {
    ScriptedPipeline p;  // the same stall; the first exploration finds nothing, then ranks 4
    for (const double e : {0.3, 0.5, 0.5, 0.5, 0.5}) p.views.push_back(eight_views(30, e));
    p.views.push_back(eight_views(0, 0.5));
    p.model_plans = {chosen(7), chosen(7), chosen(7), chosen(7), chosen(4)};
    for (int i = 0; i < 5; ++i) p.motions.push_back(reached());
    p.explore_plans = {no_view};
    const RunRecord run = Coordinator(p, s).run();
    ASSERT_EQ(run.iterations.size(), 6u);
    EXPECT_EQ(p.explore_calls, 1);  // at the 4th; the 5th's view is the 5th best: taken
    EXPECT_EQ(run.exploration_views, 0);
    for (std::size_t i = 0; i < 5; ++i) EXPECT_EQ(run.iterations[i].phase, Phase::kModelling) << "iteration " << i + 1;
  }
}

TEST(Coordinator, StopsOnViewBudgetAndPlateau) {
  std::vector<ViewPlan> growing;
  for (int i = 0; i < 10; ++i) growing.push_back(view_plan(30, 0.1 * i));
  CoordinatorSettings s;
  s.max_views = 4;
  EXPECT_EQ(modelling_run(growing, s).iterations.size(), 4u);

  CoordinatorSettings three;
  three.plateau_views = 3;
  std::vector<ViewPlan> flat;
  for (int i = 0; i < 10; ++i) flat.push_back(view_plan(30, i < 2 ? 0.3 * i : 0.6));
  const RunRecord run = modelling_run(flat, three);
  EXPECT_NE(run.termination.find("grew less than"), std::string::npos);
  EXPECT_EQ(run.iterations.size(), 6u);  // estimates 0, .3, .6, .6, .6, .6: no gain over the last 3 views at the 6th

  // A dip is no plateau: what counts is the best estimate, now against 3 views ago.
  std::vector<ViewPlan> dip;
  for (const double e : {0.0, 0.3, 0.6, 0.62, 0.64, 0.58, 0.66, 0.66, 0.66, 0.66, 0.66, 0.66}) dip.push_back(view_plan(30, e));
  const RunRecord dipped = modelling_run(dip, three);
  EXPECT_NE(dipped.termination.find("grew less than"), std::string::npos);
  // The last estimate minus the one 3 views before would have ended it at the 6th (.58 - .6);
  // the best (.66 since the 7th) is no better than 3 views before only at the 10th.
  EXPECT_EQ(dipped.iterations.size(), 10u);

  // Nor while the targets grow: the estimate is flat, but the targets left rise until the 7th
  // view; they fall from the 8th, and at the 9th they are no more than 3 views before (36, 36).
  std::vector<ViewPlan> finding;
  for (const int t : {30, 30, 30, 32, 34, 36, 40, 38, 36, 34, 30, 30}) finding.push_back(view_plan(t, 0.6));
  const RunRecord found = modelling_run(finding, three);
  EXPECT_NE(found.termination.find("grew less than"), std::string::npos);
  EXPECT_EQ(found.iterations.size(), 9u);
}

// n iterations that each reach a new modelling view, the estimate rising by 0.1 a view.
static void script_modelling_views(ScriptedPipeline& p, int n) {
  for (int i = 0; i < n; ++i) {
    p.views.push_back(view_plan(30, 0.1 * i));
    p.model_plans.push_back(ok_plan());
    p.motions.push_back(reached());
  }
}

// The stall: the model stops at its first scan while the estimate (here scripted) keeps rising.
// From the fifth modelling scan in a row that fused nothing, every progress line says so; the run
// ends on its budget and says that its model had stopped growing, and how many scans never fused.
TEST(Coordinator, AModelThatStopsGrowingIsSaidInEveryLineAndAtTheEnd) {
  ScriptedPipeline p;
  p.model_frozen_after = 1;
  script_modelling_views(p, 8);
  CoordinatorSettings s;
  s.max_views = 8;
  std::vector<IterationRecord> lines;
  Coordinator c(p, s, [&](const IterationRecord& r) { lines.push_back(r); });
  const RunRecord run = c.run();
  ASSERT_EQ(run.iterations.size(), 8u);
  ASSERT_EQ(lines.size(), 8u);
  for (std::size_t i = 0; i < lines.size(); ++i) {
    EXPECT_EQ(lines[i].modelling_scans_unfused, static_cast<int>(i));
    EXPECT_EQ(lines[i].model_version, 1u);
    const bool says = lines[i].note.find("model not growing: ") != std::string::npos;
    EXPECT_EQ(says, i >= 5) << i << ": " << lines[i].note;
  }
  EXPECT_TRUE(run.model_stalled);
  EXPECT_EQ(run.scans_never_fused, 7);
  EXPECT_EQ(run.modelling_scans, 7);
  EXPECT_EQ(run.modelling_scans_unfused, 7);
  EXPECT_NE(run.termination.find("view budget of 8 reached"), std::string::npos);
  EXPECT_NE(run.termination.find("the model had stopped growing"), std::string::npos) << run.termination;
}

// A model that grows again clears the count; exploration scans (not meant to see the object)
// neither count nor clear it.
TEST(Coordinator, AModelThatGrowsAgainIsNotStalled) {
  ScriptedPipeline p;
  p.model_frozen_after = 1;
  script_modelling_views(p, 8);
  CoordinatorSettings s;
  s.max_views = 4;
  const RunRecord stalled_short = Coordinator(p, s).run();
  EXPECT_FALSE(stalled_short.model_stalled);  // 3 unfused modelling scans: below model_stall_scans
  EXPECT_EQ(stalled_short.scans_never_fused, 3);
  ScriptedPipeline q;
  script_modelling_views(q, 8);
  s.max_views = 8;
  const RunRecord growing = Coordinator(q, s).run();
  EXPECT_FALSE(growing.model_stalled);
  EXPECT_EQ(growing.scans_never_fused, 0);
  for (const auto& r : growing.iterations) EXPECT_EQ(r.modelling_scans_unfused, 0);
}

// No candidate left three iterations in a row: the run ends there instead of exploring to its
// budget (two explorations happen first; a candidate in between resets the count).
TEST(Coordinator, EndsWhenNoViewCandidateIsLeft) {
  ScriptedPipeline p;
  ViewPlan none;
  none.targets = 30;
  none.coverage_estimate = 0.8;
  p.views = {view_plan(30, 0.5), none, none, view_plan(30, 0.6), none, none, none, view_plan(30, 0.7)};
  p.model_plans = {ok_plan(), ok_plan()};
  p.explore_plans = {ok_plan(), ok_plan(), ok_plan(), ok_plan()};
  for (int i = 0; i < 7; ++i) p.motions.push_back(reached());
  const RunRecord run = Coordinator(p, {}).run();
  EXPECT_EQ(run.iterations.size(), 7u);
  EXPECT_EQ(p.explore_calls, 4);
  EXPECT_FALSE(run.aborted);
  EXPECT_EQ(run.termination, "no view candidate left for the 30 targets over 3 iterations");
}

TEST(Coordinator, RetriesATimedOutScanOnceThenGivesUpWithAReason) {
  ScriptedPipeline p;
  p.scan_timeouts = 1;
  p.views = {view_plan(0, 0.0)};
  CoordinatorSettings s;
  s.max_views = 1;
  EXPECT_EQ(Coordinator(p, s).run().iterations.size(), 1u);

  ScriptedPipeline dead;
  dead.scan_timeouts = 5;
  const RunRecord run = Coordinator(dead, {}).run();
  EXPECT_TRUE(run.aborted);
  EXPECT_NE(run.termination.find("no range image"), std::string::npos);
}

TEST(Coordinator, ACollisionEndsTheRunAndIsCounted) {
  ScriptedPipeline p;
  p.views = {view_plan(50, 0.3)};
  p.model_plans = {ok_plan()};
  MotionOutcome hit;
  hit.collision = true;
  hit.reason = "link 4 hit obstacle";
  p.motions = {hit};
  const RunRecord run = Coordinator(p, {}).run();
  EXPECT_EQ(run.collisions, 1);
  EXPECT_TRUE(run.aborted);
}

TEST(Coordinator, RepeatedPlanningFailureEndsTheRunWithoutHanging) {
  ScriptedPipeline p;
  MotionPlan none;
  none.status = PlanStatus::kNoIk;
  MotionPlan no_explore;
  no_explore.status = PlanStatus::kNothingToExplore;
  for (int i = 0; i < 10; ++i) {
    p.views.push_back(view_plan(50, 0.1 + 0.1 * i));
    p.model_plans.push_back(none);
    p.explore_plans.push_back(no_explore);
  }
  const RunRecord run = Coordinator(p, {}).run();
  EXPECT_EQ(run.iterations.size(), 4u);
  EXPECT_NE(run.termination.find("no reachable view after 4"), std::string::npos);
}

TEST(Coordinator, StopRequestEndsTheRun) {
  ScriptedPipeline p;
  p.stop = true;
  const RunRecord run = Coordinator(p, {}).run();
  EXPECT_TRUE(run.aborted);
  EXPECT_EQ(run.termination, "stop requested");
}
