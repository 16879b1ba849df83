#include "vantage/coordinator/coordinator.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <optional>
#include <utility>

namespace vantage::coordinator {

std::string_view to_string(Phase phase) { return phase == Phase::kModelling ? "modelling" : "exploration"; }

std::string_view to_string(State state) {
  switch (state) {
    case State::kScan: return "scan";
    case State::kPlanViews: return "plan-views";
    case State::kPlanModelling: return "plan-modelling";
    case State::kPlanExploration: return "plan-exploration";
    case State::kMove: return "move";
    case State::kDone: return "done";
  }
  return "unknown";
}

Coordinator::Coordinator(Pipeline& pipeline, CoordinatorSettings settings, ProgressFn progress)
    : pipeline_(pipeline), settings_(settings), progress_(std::move(progress)) {}

template <typename T, typename F>
Expected<T> Coordinator::with_retries(F&& step) {
  Expected<T> result = step();
  for (int attempt = 0; attempt < settings_.retries && !result && result.error().code == ErrorCode::kTimeout &&
                        !pipeline_.stop_requested();
       ++attempt) {
    result = step();
  }
  return result;
}

namespace {

// The scans taken from modelling views (and the first): exploration views are meant to open up
// the C-space, not to grow the model, so they count towards neither a stall nor a plateau.
std::vector<const IterationRecord*> modelling_scans(const std::vector<IterationRecord>& done) {
  std::vector<const IterationRecord*> scans;
  for (std::size_t i = 0; i < done.size(); ++i) {
    if (i == 0 || (done[i - 1].moved && done[i - 1].phase == Phase::kModelling)) scans.push_back(&done[i]);
  }
  return scans;
}

// The best estimate over the last n scans against the best before them; nullopt with fewer than
// n + 1. The best, not the last: the estimate dips when scans reveal new surface (a bunny run
// ended at 90.7 % of its scannable surface, 74 targets left, on a dip of 2.5 % in its last view).
std::optional<double> best_estimate_gain(const std::vector<const IterationRecord*>& scans, int views) {
  const auto n = static_cast<std::size_t>(views);
  if (n == 0 || scans.size() <= n) return std::nullopt;
  const auto by_estimate = [](const IterationRecord* a, const IterationRecord* b) {
    return a->coverage_estimate < b->coverage_estimate;
  };
  const auto window = scans.end() - static_cast<std::ptrdiff_t>(n);
  const double best_before = (*std::max_element(scans.begin(), window, by_estimate))->coverage_estimate;
  const double best_since = (*std::max_element(window, scans.end(), by_estimate))->coverage_estimate;
  return best_since - best_before;
}

}  // namespace

bool Coordinator::plateaued(const std::vector<IterationRecord>& done) const {
  const auto scans = modelling_scans(done);
  const auto gain = best_estimate_gain(scans, settings_.plateau_views);
  if (!gain || *gain >= settings_.plateau_gain) return false;
  // Nor while the scans keep finding surface to see: more targets left than plateau_views views
  // ago (a fresh-clone bunny run ended at 94.5 % of its scannable surface, its targets up from 44
  // to 75 over those 10 views).
  const auto n = static_cast<std::size_t>(settings_.plateau_views);
  return scans.back()->targets <= scans[scans.size() - n - 1]->targets;
}

namespace {

// Each state's wait is bounded by one of the settings' timeouts.
struct StateBound {
  State state;
  double CoordinatorSettings::*timeout_s;
};
constexpr StateBound kBounds[] = {
    {State::kScan, &CoordinatorSettings::scan_timeout_s},           // scan, map and model include it
    {State::kPlanViews, &CoordinatorSettings::view_timeout_s},      // the NBV's candidates
    {State::kPlanModelling, &CoordinatorSettings::plan_timeout_s},  // each motion request
    {State::kPlanExploration, &CoordinatorSettings::plan_timeout_s},
    {State::kMove, &CoordinatorSettings::motion_timeout_s},  // the arm's motion
};

struct Transition {
  State from;
  StepEvent on;
  State to;
};
// The transitions, all of them.
constexpr Transition kTransitions[] = {
    {State::kScan, StepEvent::kOk, State::kPlanViews},
    {State::kScan, StepEvent::kEnd, State::kDone},
    {State::kPlanViews, StepEvent::kOk, State::kPlanModelling},
    {State::kPlanViews, StepEvent::kRetry, State::kScan},  // the NBV lacks the scan: another from here
    {State::kPlanViews, StepEvent::kEnd, State::kDone},
    {State::kPlanModelling, StepEvent::kOk, State::kMove},  // a modelling view, or the exploration a stall asked for
    {State::kPlanModelling, StepEvent::kNoModellingView, State::kPlanExploration},
    {State::kPlanExploration, StepEvent::kOk, State::kMove},
    {State::kPlanExploration, StepEvent::kRetry, State::kScan},
    {State::kPlanExploration, StepEvent::kEnd, State::kDone},
    {State::kMove, StepEvent::kOk, State::kScan},
    {State::kMove, StepEvent::kRetry, State::kScan},
    {State::kMove, StepEvent::kEnd, State::kDone},
};

}  // namespace

// A pair the table lacks is a bug in a step: the run ends rather than loops.
State next_state(State from, StepEvent event) {
  for (const auto& t : kTransitions)
    if (t.from == from && t.on == event) return t.to;
  return State::kDone;
}

using Clock = std::chrono::steady_clock;

struct Coordinator::RunState {
  explicit RunState(const CoordinatorSettings& s) : settings(s) {}
  const CoordinatorSettings& settings;
  RunRecord run;
  Clock::time_point run_start = Clock::now();
  Joints current = Joints::Zero();
  bool finished = false;
  int consecutive_failures = 0;
  int without_candidates = 0;                    // iterations in a row whose view plan had no candidate left
  std::uint64_t next_sequence = 1;               // the next scan's sequence
  std::string resumed_note;                      // for the first iteration after a restart
  std::vector<geometry::Pose> taken_views;       // modelling views the arm reached
  std::vector<geometry::Pose> infeasible_views;  // views the motion planner can never reach
  // The iteration under way.
  int iteration = 0;
  Clock::time_point iteration_start;
  IterationRecord record;  // until plan_views files it in run.iterations
  ScanOutcome scan;
  ViewPlan views;
  Expected<MotionPlan> plan = fail(ErrorCode::kFailed, "no view candidates");
  bool near_taken = false;     // the plan is to a view near the sensor: the best views are all out of reach
  double planned_work_s = 0.0;  // deterministic mode: the motion requests' work so far

  IterationRecord& rec() { return run.iterations.back(); }
  void note(const std::string& what) { rec().note += (rec().note.empty() ? "" : "; ") + what; }

  // The iteration's compute budget: what the stages so far left of it (when there is one).
  bool budgeted() const { return settings.compute_budget_s > 0.0; }
  double spent_s() { return settings.deterministic ? settings.deterministic_stages_s + planned_work_s : rec().planning_compute_s(); }
  double left_s() { return settings.compute_budget_s - settings.budget_margin_s - spent_s(); }
  double modelling_budget(double cap) {
    return budgeted() ? std::clamp(left_s() - settings.explore_reserve_s, settings.min_plan_budget_s, cap) : cap;
  }
  // Path search is every plan request of the iteration: a failed modelling attempt counts too.
  // The roadmap update the motion service made for this map version counts as soon as a reply
  // reports it: it is part of what the budget has left.
  void account(const Expected<MotionPlan>& p) {
    if (!p) return;
    rec().path_search_s += p->path_search_s;
    planned_work_s += p->work_s;
    if (p->roadmap_update_s > 0.0) rec().roadmap_update_s = p->roadmap_update_s;
  }
  // A view taken before is not taken again: when the scan from it did not remove its targets (the
  // arm's own links hid them, or registration refused it), the planner would propose it over and
  // over. Nor is one the motion planner found infeasible (no IK, every goal collides): late in a
  // run all of the best candidates were. The cone's roll is free, so views compare by position
  // and viewing axis.
  void drop_ruled_out(std::vector<ViewCandidate>& candidates) const {
    const auto same_view = [&](const geometry::Pose& a, const geometry::Pose& b) {
      return (a.translation() - b.translation()).norm() < settings.same_view_m &&
             a.linear().col(2).dot(b.linear().col(2)) > std::cos(settings.same_view_rad);
    };
    std::erase_if(candidates, [&](const ViewCandidate& c) {
      const auto is_c = [&](const geometry::Pose& t) { return same_view(t, c.T_world_sensor); };
      return std::any_of(taken_views.begin(), taken_views.end(), is_c) ||
             std::any_of(infeasible_views.begin(), infeasible_views.end(), is_c);
    });
    if (static_cast<int>(candidates.size()) > settings.top_k) candidates.resize(static_cast<std::size_t>(settings.top_k));
  }
};

Seconds Coordinator::bound() const {
  for (const auto& b : kBounds)
    if (b.state == state_) return Seconds(settings_.*b.timeout_s);
  return Seconds(0.0);
}

void Coordinator::finish(RunState& rs, std::string why, bool aborted) {
  rs.run.termination = std::move(why);
  rs.run.aborted = aborted;
  rs.finished = true;
}

void Coordinator::end_iteration(RunState& rs) {
  rs.rec().iteration_s = Seconds(Clock::now() - rs.iteration_start).count();
  if (progress_) progress_(rs.rec());
}

void recount(RunRecord& done) {
  done.registration_failures = static_cast<int>(std::count_if(done.iterations.begin(), done.iterations.end(),
                                                              [](const IterationRecord& r) { return r.iteration > 1 && !r.registered; }));
  done.exploration_views = static_cast<int>(std::count_if(done.iterations.begin(), done.iterations.end(),
                                                          [](const IterationRecord& r) { return r.phase == Phase::kExploration; }));
}

namespace {

// What the run's steps share, back from the iterations a coordinator that died had recorded.
// The views it had taken are those its modelling motions reached; the failures in a row, the
// iterations since the last motion that reached.
void restore(RunRecord& run, std::vector<geometry::Pose>& taken_views, int& consecutive_failures, double& elapsed_s) {
  recount(run);
  for (const IterationRecord& r : run.iterations) {
    if (r.moved && r.phase == Phase::kModelling) taken_views.push_back(r.T_world_view);
    consecutive_failures = r.moved ? 0 : consecutive_failures + 1;
    elapsed_s += r.iteration_s;
  }
}

}  // namespace

RunRecord Coordinator::run(const std::optional<Resume>& resume) {
  RunState rs(settings_);
  state_ = State::kScan;
  if (resume) {
    rs.run = resume->done;
    if (!rs.run.termination.empty()) {  // it had ended: nothing is left to do
      state_ = State::kDone;
      return rs.run;
    }
    double elapsed_s = 0.0;
    restore(rs.run, rs.taken_views, rs.consecutive_failures, elapsed_s);
    rs.run_start -= std::chrono::duration_cast<Clock::duration>(Seconds(elapsed_s));
    rs.iteration = rs.run.iterations.empty() ? 0 : rs.run.iterations.back().iteration;
    rs.next_sequence = resume->next_scan_sequence;
    rs.resumed_note = fmt::format("the coordinator was started again after iteration {}", rs.iteration);
  }
  auto start = pipeline_.joints(bound());
  if (!start) {
    finish(rs, "no joint state from the arm: " + start.error().describe(), true);
    state_ = State::kDone;
    return rs.run;
  }
  rs.current = *start;
  using Step = Event (Coordinator::*)(RunState&);
  constexpr std::pair<State, Step> kSteps[] = {
      {State::kScan, &Coordinator::scan},
      {State::kPlanViews, &Coordinator::plan_views},
      {State::kPlanModelling, &Coordinator::plan_modelling},
      {State::kPlanExploration, &Coordinator::plan_exploration},
      {State::kMove, &Coordinator::move},
  };
  while (state_ != State::kDone) {
    const Step step = std::find_if(std::begin(kSteps), std::end(kSteps), [&](const auto& s) { return s.first == state_; })->second;
    state_ = next_state(state_, (this->*step)(rs));
  }
  RunRecord& run = rs.run;
  run.total_s = Seconds(Clock::now() - rs.run_start).count();
  if (!run.iterations.empty()) {
    const IterationRecord& last = run.iterations.back();
    run.scans_never_fused = std::max<int>(0, static_cast<int>(run.iterations.size()) - static_cast<int>(last.model_version));
    for (std::size_t i = 1; i < run.iterations.size(); ++i) {
      const IterationRecord& before = run.iterations[i - 1];
      if (!before.moved || before.phase != Phase::kModelling) continue;
      ++run.modelling_scans;
      run.modelling_scans_unfused += run.iterations[i].model_version == before.model_version;
    }
    run.model_stalled = settings_.model_stall_scans > 0 && last.modelling_scans_unfused >= settings_.model_stall_scans;
    if (run.model_stalled) {
      run.termination += fmt::format("; but the model had stopped growing: its last {} modelling scans fused nothing",
                                     last.modelling_scans_unfused);
    }
  }
  return run;
}

// Scan, and wait until the map and the model include it.
Coordinator::Event Coordinator::scan(RunState& rs) {
  if (pipeline_.stop_requested()) {
    finish(rs, "stop requested", true);
    return Event::kEnd;
  }
  rs.iteration_start = Clock::now();
  rs.record = IterationRecord{};
  rs.record.iteration = ++rs.iteration;
  rs.record.note = std::exchange(rs.resumed_note, {});
  rs.near_taken = false;
  rs.planned_work_s = 0.0;
  IterationRecord& record = rs.record;
  const std::uint64_t seq = rs.next_sequence++;
  auto scanned = with_retries<ScanOutcome>([&] { return pipeline_.scan(seq, bound()); });
  if (!scanned) {
    finish(rs, "scan failed: " + scanned.error().describe(), true);
    return Event::kEnd;
  }
  rs.scan = *scanned;
  record.scan_sequence = scanned->sequence;
  record.scan_s = scanned->scan_s;
  record.map_update_s = scanned->map_update_s;
  record.registration_s = scanned->registration_s;
  record.roadmap_update_s = scanned->roadmap_update_s;
  record.registered = scanned->registered;
  record.map_version = scanned->map_version;
  record.model_version = scanned->model_version;
  {
    // Only modelling scans are meant to see the object: an exploration scan that fuses nothing
    // neither counts towards a frozen model nor clears one.
    const IterationRecord* last = rs.run.iterations.empty() ? nullptr : &rs.run.iterations.back();
    const bool modelling_scan = last && last->moved && last->phase == Phase::kModelling;
    if (last && scanned->model_version == last->model_version)
      record.modelling_scans_unfused = last->modelling_scans_unfused + (modelling_scan ? 1 : 0);
  }
  if (!scanned->registered && rs.iteration > 1) {
    ++rs.run.registration_failures;
    record.note += (record.note.empty() ? "" : "; ") + ("registration refused: " + scanned->registration_note);
  }
  return Event::kOk;
}

// View planning on exactly the state that includes this scan; then the termination criteria.
Coordinator::Event Coordinator::plan_views(RunState& rs) {
  // Ask for more candidates as views are ruled out below, so that top_k remain.
  const int ask =
      std::min(settings_.top_k + static_cast<int>(rs.taken_views.size() + rs.infeasible_views.size()), kMaxCandidates);
  auto views = with_retries<ViewPlan>([&] { return pipeline_.plan_views(rs.scan, ask, 0.0, bound()); });
  if (!views && views.error().code == ErrorCode::kVersionMismatch) {
    // nbv lacks this scan (an nbv started again never got its image): one more from here.
    rs.record.note += (rs.record.note.empty() ? "" : "; ") + ("no view plan (" + views.error().message + "): scanning again");
    rs.run.iterations.push_back(rs.record);
    end_iteration(rs);
    if (rs.iteration >= settings_.max_views) {
      finish(rs, fmt::format("view budget of {} reached", settings_.max_views), false);
      return Event::kEnd;
    }
    if (++rs.consecutive_failures >= settings_.max_consecutive_failures) {
      finish(rs, fmt::format("no view plan after {} scans: {}", rs.consecutive_failures, views.error().describe()), true);
      return Event::kEnd;
    }
    return Event::kRetry;
  }
  if (!views) {
    finish(rs, "view planning failed: " + views.error().describe(), true);
    rs.run.iterations.push_back(rs.record);
    return Event::kEnd;
  }
  rs.record.targets = views->targets;
  rs.record.coverage_estimate = views->coverage_estimate;
  rs.record.nbv_s = views->nbv_s;
  rs.record.target_update_s = views->target_update_s;
  rs.run.iterations.push_back(rs.record);
  rs.views = std::move(*views);
  IterationRecord& rec = rs.rec();
  const bool model_frozen = settings_.model_stall_scans > 0 && rec.modelling_scans_unfused >= settings_.model_stall_scans;
  if (model_frozen) {
    rec.note = fmt::format("model not growing: {} modelling scans in a row fused nothing (model v{}){}{}",
                           rec.modelling_scans_unfused, rec.model_version, rec.note.empty() ? "" : "; ", rec.note);
  }
  if (rs.iteration > 1 && rs.views.targets == 0) {
    finish(rs, "no target points left", false);
  } else if (rs.views.coverage_estimate >= settings_.target_coverage) {
    finish(rs, fmt::format("coverage estimate {:.1f} % reached", 100.0 * rs.views.coverage_estimate), false);
  } else if (plateaued(rs.run.iterations)) {
    finish(rs,
           fmt::format("coverage estimate grew less than {:.1f} % over {} views", 100.0 * settings_.plateau_gain,
                       settings_.plateau_views),
           false);
  } else if (rs.iteration >= settings_.max_views) {
    finish(rs, fmt::format("view budget of {} reached", settings_.max_views), false);
  }
  if (rs.finished) {
    end_iteration(rs);
    return Event::kEnd;
  }
  rs.drop_ruled_out(rs.views.candidates);
  rs.without_candidates = rs.views.candidates.empty() ? rs.without_candidates + 1 : 0;
  if (settings_.max_iterations_without_candidates > 0 &&
      rs.without_candidates >= settings_.max_iterations_without_candidates) {
    finish(rs,
           fmt::format("no view candidate left for the {} targets over {} iterations", rs.views.targets,
                       rs.without_candidates),
           false);
    end_iteration(rs);
    return Event::kEnd;
  }
  return Event::kOk;
}

// Modelling phase: the first reachable candidate (or one near the sensor); else exploration.
Coordinator::Event Coordinator::plan_modelling(RunState& rs) {
  rs.plan = request_views(rs, rs.views.candidates, Seconds(rs.modelling_budget(bound().count())));
  const bool near_affordable = !rs.budgeted() || rs.left_s() - settings_.explore_reserve_s >= settings_.min_plan_budget_s;
  const bool try_near = (!rs.plan || rs.plan->status != PlanStatus::kOk) && settings_.near_radius_m > 0.0;
  if (try_near && !near_affordable) {
    rs.note(fmt::format("no budget left for views within {:.2f} m", settings_.near_radius_m));
  } else if (try_near) {
    try_near_views(rs);
  }
  explore_if_stalled(rs);
  if (rs.rec().phase == Phase::kExploration) return Event::kOk;  // the stall's exploration replaces the modelling plan
  if (!rs.plan || rs.plan->status != PlanStatus::kOk) return Event::kNoModellingView;
  rs.rec().phase = Phase::kModelling;
  rs.rec().T_world_view = rs.views.candidates.at(static_cast<std::size_t>(rs.plan->chosen_candidate)).T_world_sensor;
  return Event::kOk;
}

Expected<MotionPlan> Coordinator::request_views(RunState& rs, const std::vector<ViewCandidate>& candidates,
                                                Seconds budget) {
  Expected<MotionPlan> p = fail(ErrorCode::kFailed, "no view candidates");
  if (candidates.empty()) return p;
  p = with_retries<MotionPlan>([&] { return pipeline_.plan_to_views(rs.current, candidates, rs.scan.map_version, budget); });
  rs.account(p);
  if (p) {
    for (const int i : p->infeasible_candidates)
      if (i >= 0 && static_cast<std::size_t>(i) < candidates.size())
        rs.infeasible_views.push_back(candidates[static_cast<std::size_t>(i)].T_world_sensor);
  }
  return p;
}

// None of the best views is reachable: the best of those a short sensor motion reaches (they see
// targets too) before exploring. The best views lie far from the sensor early on, behind space
// the arm has not seen.
void Coordinator::try_near_views(RunState& rs) {
  auto near = with_retries<ViewPlan>([&] {
    return pipeline_.plan_views(rs.scan, settings_.top_k, settings_.near_radius_m, Seconds(settings_.view_timeout_s));
  });
  if (!near) return;
  rs.rec().nbv_s += near->nbv_s;
  rs.drop_ruled_out(near->candidates);
  // Only those that see a good part of what the best view would: a view that sees a few targets
  // adds little and counts towards the plateau that ends the run.
  const int best = rs.views.candidates.empty() ? 0 : rs.views.candidates.front().score;
  std::erase_if(near->candidates, [&](const ViewCandidate& c) { return c.score < settings_.near_min_score_fraction * best; });
  Expected<MotionPlan> near_plan =
      request_views(rs, near->candidates, Seconds(rs.modelling_budget(settings_.near_plan_budget_s)));
  if (near_plan && near_plan->status == PlanStatus::kOk) {
    rs.note(fmt::format("best views unreachable: a view within {:.2f} m", settings_.near_radius_m));
    rs.plan = std::move(near_plan);
    rs.views.candidates = std::move(near->candidates);
    rs.near_taken = true;
  }
}

// Modelling has stalled and the best views are out of reach: explore towards them instead (late
// in bunny runs most modelling views added next to nothing while the views that would see the
// rear underside waited on unknown space beside the arm). Every other iteration at most, so that
// the plateau, which counts modelling views, still comes.
void Coordinator::explore_if_stalled(RunState& rs) {
  const Expected<MotionPlan>& plan = rs.plan;
  const bool reachable_is_poor =
      plan && plan->status == PlanStatus::kOk && !rs.near_taken && plan->chosen_candidate >= settings_.stall_min_rank;
  const auto& done = rs.run.iterations;
  const bool after_modelling = done.size() < 2 || done[done.size() - 2].phase == Phase::kModelling;
  if (!reachable_is_poor || !after_modelling || settings_.stall_views <= 0) return;
  const auto gain = best_estimate_gain(modelling_scans(done), settings_.stall_views);
  if (!gain || *gain >= settings_.stall_gain || (rs.budgeted() && rs.left_s() < settings_.min_plan_budget_s)) return;
  // Only the better views, and only what holds them back: the roadmap's own unknown space drew
  // such scans elsewhere.
  const auto ahead = std::min<std::size_t>(static_cast<std::size_t>(plan->chosen_candidate), rs.views.candidates.size());
  const std::vector<ViewCandidate> better(rs.views.candidates.begin(), rs.views.candidates.begin() + ahead);
  auto explore = with_retries<MotionPlan>([&] {
    return pipeline_.plan_exploration(rs.current, better, rs.scan.map_version,
                                      Seconds(rs.budgeted() ? rs.left_s() : settings_.plan_timeout_s),
                                      ExploreWeights::kViewsOnly);
  });
  rs.account(explore);
  if (!explore || explore->status != PlanStatus::kOk) return;
  rs.note(fmt::format("modelling stalled ({:+.2f} % over {} views), {} better views out of reach: exploring", 100.0 * *gain,
                      settings_.stall_views, plan->chosen_candidate));
  rs.rec().phase = Phase::kExploration;
  ++rs.run.exploration_views;
  rs.plan = std::move(explore);
}

// No modelling view reachable: an exploration view; when none, the iteration ends without a motion.
Coordinator::Event Coordinator::plan_exploration(RunState& rs) {
  {
    const std::string why = rs.plan ? fmt::format("{}: {}", to_string(rs.plan->status), rs.plan->reason)
                                    : rs.plan.error().describe();
    rs.note("no modelling view reachable (" + why + ")");
  }
  rs.rec().phase = Phase::kExploration;
  ++rs.run.exploration_views;
  // All that is left of the budget; at least min_plan_budget_s, even when the stages before spent
  // it all (an iteration without a motion would cost a scan).
  const double explore_budget = rs.budgeted() ? std::max(rs.left_s(), settings_.min_plan_budget_s) : bound().count();
  const auto explore = [&](double budget_s) {
    auto p = with_retries<MotionPlan>([&] {
      return pipeline_.plan_exploration(rs.current, rs.views.candidates, rs.scan.map_version, Seconds(budget_s),
                                        ExploreWeights::kViewsAndRoadmap);
    });
    rs.account(p);
    return p;
  };
  rs.plan = explore(explore_budget);
  if (rs.budgeted() && rs.plan && rs.plan->status == PlanStatus::kTimeout) {
    // Out of time is no reason to lose the iteration (a scan from where the arm stands adds
    // little): once more with the planner's own budget, over the iteration's.
    rs.rec().note += "; exploration retried over the budget";
    rs.plan = explore(bound().count());
  }
  if (rs.plan && rs.plan->status == PlanStatus::kOk) return Event::kOk;
  const std::string why =
      rs.plan ? fmt::format("{}: {}", to_string(rs.plan->status), rs.plan->reason) : rs.plan.error().describe();
  rs.rec().note += "; exploration failed (" + why + ")";
  if (++rs.consecutive_failures >= settings_.max_consecutive_failures)
    finish(rs, fmt::format("no reachable view after {} attempts ({})", rs.consecutive_failures, why), false);
  end_iteration(rs);
  return rs.finished ? Event::kEnd : Event::kRetry;
}

Coordinator::Event Coordinator::move(RunState& rs) {
  IterationRecord& rec = rs.rec();
  const MotionPlan& plan = *rs.plan;
  rec.trajectory = plan.trajectory;  // recorded whatever happens: a collision's motion can be replayed
  auto moved = pipeline_.execute(plan.trajectory, bound());
  if (!moved) {
    finish(rs, "arm did not answer: " + moved.error().describe(), true);
    end_iteration(rs);
    return Event::kEnd;
  }
  rec.motion_s = moved->motion_s;
  if (moved->collision) {
    ++rs.run.collisions;
    finish(rs, "real collision: " + moved->reason, true);
    end_iteration(rs);
    return Event::kEnd;
  }
  if (!moved->reached) {
    rec.note += "; motion rejected: " + moved->reason;
    // From where the arm measures itself: a motion interrupted part way (an arm_sim that died and
    // was started again) left it between start and goal.
    rs.current = moved->final_joints;
    if (++rs.consecutive_failures >= settings_.max_consecutive_failures)
      finish(rs, "arm rejected " + std::to_string(rs.consecutive_failures) + " motions: " + moved->reason, true);
    end_iteration(rs);
    return rs.finished ? Event::kEnd : Event::kRetry;
  }
  rs.consecutive_failures = 0;
  rs.current = moved->final_joints;
  rec.moved = true;
  if (rec.phase == Phase::kExploration) rec.T_world_view = plan.goal_T_world_sensor;
  if (rec.phase == Phase::kModelling) rs.taken_views.push_back(rec.T_world_view);
  rec.joint_path_rad = plan.joint_path_rad;
  rec.cartesian_path_m = plan.cartesian_path_m;
  end_iteration(rs);
  return Event::kOk;
}

}  // namespace vantage::coordinator
