#include "vantage/motion/roadmap.hpp"

#include <ompl/datastructures/NearestNeighborsGNAT.h>
#include <ompl/util/RandomNumbers.h>

#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <limits>
#include <mutex>
#include <queue>
#include <system_error>
#include <thread>

#include "vantage/core/parallel.hpp"

namespace vantage::motion {

std::string_view to_string(QueryFailure failure) {
  switch (failure) {
    case QueryFailure::kStartNotFree: return "start configuration not in known free space";
    case QueryFailure::kStartNotConnected: return "start cannot be connected to the roadmap";
    case QueryFailure::kGoalsNotConnected: return "no goal can be connected to the roadmap";
    case QueryFailure::kNoPath: return "start and goals lie in different known-free components";
    case QueryFailure::kTimeout: return "timeout";
  }
  return "unknown";
}

namespace {

constexpr std::uint32_t kEdgeBit = 0x80000000u;
constexpr std::uint32_t kQueryId = 0x7fffffffu;  // the scratch point of nearest-neighbour queries

struct Watch {
  std::uint32_t item;   // sample id, or edge id | kEdgeBit
  std::uint32_t epoch;  // the item's epoch when registered; stale once the item is re-checked
};

struct SampleData {
  Joints q;
  SampleState state = SampleState::kWaiting;
  std::uint32_t epoch = 0;
  Eigen::Vector3f blocker{0, 0, 0};
  std::vector<std::uint32_t> edges;
};

struct Job {
  std::uint32_t edge = 0;
  Joints a, b;
};

struct EdgeData {
  std::uint32_t a = 0, b = 0;
  EdgeState state = EdgeState::kInactive;
  std::int8_t self = -1;  // -1 not yet checked, 0 free, 1 self-colliding
  std::int32_t hint = -1;  // motion sample where the last map check stopped (tried first next time)
  std::uint32_t epoch = 0;
  double length = 0.0;
  Eigen::Vector3f blocker{0, 0, 0};
};

// Self-collision of candidate edges on a background thread: it never depends on the map, so the
// whole candidate graph can be done ahead of the updates that need it. The main thread takes the
// results when it needs them and computes an edge itself when it is not done yet (then tells the
// worker to skip it).
class SelfWorker {
 public:
  explicit SelfWorker(const WorkspaceChecker& checker) : checker_(checker) {}
  ~SelfWorker() { stop(); }
  SelfWorker(const SelfWorker&) = delete;
  SelfWorker& operator=(const SelfWorker&) = delete;

  void push(std::vector<Job>&& jobs) {
    if (jobs.empty()) return;
    {
      std::lock_guard lk(mu_);
      if (next_ == jobs_.size()) {
        jobs_.clear();
        next_ = 0;
      }
      jobs_.insert(jobs_.end(), std::make_move_iterator(jobs.begin()), std::make_move_iterator(jobs.end()));
      if (!thread_.joinable()) {
        try {
          thread_ = std::thread([this] { run(); });
        } catch (const std::system_error&) {  // none to be had: updates compute on demand
        }
      }
    }
    cv_.notify_one();
  }
  // While paused (an update runs on both cores) the worker takes no new job.
  void pause(bool on) {
    {
      std::lock_guard lk(mu_);
      paused_ += on ? 1 : -1;
    }
    if (!on) cv_.notify_one();
  }
  void skip(std::uint32_t edge) {
    std::lock_guard lk(mu_);
    if (skip_.size() <= edge) skip_.resize(edge + 1, 0);
    skip_[edge] = 1;
  }
  // Moves the finished results into `out` (cleared first).
  void take(std::vector<std::pair<std::uint32_t, std::int8_t>>& out) {
    out.clear();
    std::lock_guard lk(mu_);
    out.swap(done_);
  }
  // Stops the thread and forgets every job and result (the candidate graph is rebuilt).
  void stop() {
    {
      std::lock_guard lk(mu_);
      stop_ = true;
    }
    cv_.notify_all();
    if (thread_.joinable()) thread_.join();
    stop_ = false;
    jobs_.clear();
    next_ = 0;
    done_.clear();
    skip_.clear();
  }

 private:
  void run() {
    std::unique_lock lk(mu_);
    for (;;) {
      cv_.wait(lk, [&] { return stop_ || (paused_ == 0 && next_ < jobs_.size()); });
      if (stop_) return;
      const Job job = jobs_[next_++];
      if (job.edge < skip_.size() && skip_[job.edge]) continue;
      lk.unlock();
      const bool self = checker_.motion_self_collision(job.a, job.b);
      lk.lock();
      done_.emplace_back(job.edge, self ? 1 : 0);
    }
  }

  const WorkspaceChecker& checker_;
  std::mutex mu_;
  std::condition_variable cv_;
  std::vector<Job> jobs_;
  std::size_t next_ = 0;
  std::vector<std::pair<std::uint32_t, std::int8_t>> done_;
  std::vector<std::uint8_t> skip_;
  bool stop_ = false;
  int paused_ = 0;
  std::thread thread_;
};

}  // namespace

struct Roadmap::Impl {
  const WorkspaceChecker& checker;
  Joints lower, upper;
  RoadmapSettings settings;
  const WorkClock& clock;  // deadlines are read on it; work charges it (deterministic mode)

  std::vector<SampleData> samples;
  std::vector<EdgeData> edges;
  std::vector<std::vector<Watch>> watchers;  // per brick
  std::size_t watch_count = 0;
  std::size_t watches_live = 0;  // entries left by the last compact_watches_if_grown()

  mutable Joints scratch;
  ompl::NearestNeighborsGNAT<std::uint32_t> nn;

  // Update work lists, deduplicated with a stamp per item.
  std::vector<std::uint32_t> sample_stamp, edge_stamp;
  std::uint32_t stamp = 0;
  std::vector<BrickId> touched;

  std::unique_ptr<SelfWorker> worker;  // null: self-collision on demand only
  std::vector<std::pair<std::uint32_t, std::int8_t>> self_results;

  Impl(const WorkspaceChecker& c, const Joints& lo, const Joints& hi, RoadmapSettings s, const WorkClock& wc)
      : checker(c), lower(lo), upper(hi), settings(s), clock(wc), watchers(c.brick_count()) {
    if (settings.background_self_checks && checker.concurrent()) worker = std::make_unique<SelfWorker>(checker);
    nn.setDistanceFunction([this](const std::uint32_t& x, const std::uint32_t& y) {
      return (point(x) - point(y)).norm();
    });
  }

  // Takes the background self-collision results that are ready.
  void absorb_self() {
    if (!worker) return;
    worker->take(self_results);
    for (const auto& [e, self] : self_results)
      if (e < edges.size() && edges[e].self < 0) edges[e].self = self;
  }

  // Queues edges [first, edges.size()) whose self-collision is unknown and that can still
  // become free (no dropped end), those between nodes first.
  void queue_self(std::size_t first) {
    if (!worker) return;
    std::vector<Job> jobs[3];
    for (std::size_t e = first; e < edges.size(); ++e) {
      const auto& ed = edges[e];
      if (ed.self >= 0) continue;
      const SampleState sa = samples[ed.a].state, sb = samples[ed.b].state;
      if (sa == SampleState::kDropped || sb == SampleState::kDropped) continue;
      const int k = (sa == SampleState::kNode) + (sb == SampleState::kNode);
      jobs[2 - k].push_back({static_cast<std::uint32_t>(e), samples[ed.a].q, samples[ed.b].q});
    }
    for (auto& j : jobs) worker->push(std::move(j));
  }

  const Joints& point(std::uint32_t id) const { return id == kQueryId ? scratch : samples[id].q; }

  // An entry no longer fires anything once its item was re-checked (a new epoch), blocked,
  // dropped or made inactive.
  bool watch_stale(const Watch& w) const {
    const std::uint32_t id = w.item & ~kEdgeBit;
    if ((w.item & kEdgeBit) != 0) {
      const auto& ed = edges[id];
      return ed.epoch != w.epoch || ed.state == EdgeState::kBlocked || ed.state == EdgeState::kInactive;
    }
    const auto& s = samples[id];
    return s.epoch != w.epoch || s.state == SampleState::kDropped;
  }

  // Stale entries are dropped when their brick changes, so they pile up in bricks that never do:
  // 260 million entries (2 GB) after 70 s of a bunny run. Dropping them all once the count has
  // doubled since the last pass keeps the lists at about twice what is live, at O(1) per entry.
  void compact_watches_if_grown() {
    if (watch_count <= 2 * watches_live + settings.watch_compaction_slack) return;
    std::size_t kept = 0;
    for (auto& list : watchers) {
      std::erase_if(list, [&](const Watch& w) { return watch_stale(w); });
      if (list.capacity() > 2 * list.size() + 16) list.shrink_to_fit();
      kept += list.size();
    }
    watch_count = watches_live = kept;
  }

  void watch(std::uint32_t item, std::uint32_t epoch, std::vector<BrickId>& bricks) {
    std::sort(bricks.begin(), bricks.end());
    bricks.erase(std::unique(bricks.begin(), bricks.end()), bricks.end());
    for (BrickId b : bricks) {
      if (b >= watchers.size()) continue;
      watchers[b].push_back({item, epoch});
      ++watch_count;
    }
  }

  std::vector<std::uint32_t> nearest(const Joints& q, std::size_t k) const {
    scratch = q;
    std::vector<std::uint32_t> out;
    const_cast<ompl::NearestNeighborsGNAT<std::uint32_t>&>(nn).nearestK(kQueryId, k, out);
    return out;
  }

  void link_neighbours(std::uint32_t i) {
    // k nearest samples (asking for one more: the sample itself comes back first).
    std::vector<std::uint32_t> near;
    nn.nearestK(i, settings.neighbours + 1, near);
    for (std::uint32_t j : near) {
      if (j == i) continue;
      const double d = (samples[i].q - samples[j].q).norm();
      if (d > settings.max_edge_rad) continue;
      const auto& ei = samples[i].edges;
      const bool exists = std::any_of(ei.begin(), ei.end(), [&](std::uint32_t e) {
        return edges[e].a == j || edges[e].b == j;
      });
      if (exists) continue;
      const auto e = static_cast<std::uint32_t>(edges.size());
      EdgeData ed;
      ed.a = i;
      ed.b = j;
      ed.length = d;
      edges.push_back(ed);
      samples[i].edges.push_back(e);
      samples[j].edges.push_back(e);
    }
  }

  // What a check found, computed (possibly on another thread) before it is applied in queue order.
  struct Checked {
    CheckResult r;
    std::int8_t self = -1;  // edges: self-collision, when it had to be computed
    int hint = -1;          // edges: where the map check stopped
    std::vector<BrickId> touched;
  };
  std::vector<Checked> checked;  // per queue slot; capacity reused across rounds
  std::vector<std::uint32_t> deferred;  // edges an update had no time for (update_budget_s)
  // Waiting samples an update had no time for. A fired sample's watches are gone (it re-registers
  // when checked): this list is what brings it back.
  std::vector<std::uint32_t> deferred_samples;

  // Runs fn(slot) for slot in [0, n), on two threads when allowed (the checks cost 0.05-1 ms each;
  // a thread start ~0.05 ms). fn must only touch its own slot.
  template <class Fn>
  void run_parallel(std::size_t n, Fn&& fn) {
    if (checked.size() < n) checked.resize(n);
    parallel_for(settings.threads > 1 && checker.concurrent() ? 2 : 1, n, [&](int, std::size_t slot) { fn(slot); });
  }

  void compute_sample(std::uint32_t i, Checked& c) const {
    c.touched.clear();
    c.r = checker.check_config(samples[i].q, &c.touched);
  }

  // Re-classifies one sample from its check; returns its previous state.
  SampleState apply_sample(std::uint32_t i, Checked& c, UpdateStats& st) {
    auto& s = samples[i];
    const SampleState before = s.state;
    if (before == SampleState::kDropped) return before;
    ++s.epoch;
    ++st.samples_checked;
    switch (c.r.status) {
      case Status::kFree:
        s.state = SampleState::kNode;
        break;
      case Status::kUnknown:
        s.state = SampleState::kWaiting;
        s.blocker = c.r.blocker_point_m;
        break;
      case Status::kOccupied:
        s.state = SampleState::kDropped;
        ++st.samples_dropped;
        break;
    }
    if (s.state != SampleState::kDropped) watch(i, s.epoch, c.touched);
    if (before == SampleState::kNode && s.state != SampleState::kNode) ++st.nodes_lost;
    if (before != SampleState::kNode && s.state == SampleState::kNode) ++st.nodes_added;
    return before;
  }

  // Whether an edge needs the map check (both ends nodes, not blocked for good).
  bool edge_checkable(std::uint32_t e) const {
    const auto& ed = edges[e];
    return ed.state != EdgeState::kBlocked && samples[ed.a].state == SampleState::kNode &&
           samples[ed.b].state == SampleState::kNode;
  }

  void compute_edge(std::uint32_t e, Checked& c) const {
    const auto& ed = edges[e];
    c.touched.clear();
    c.self = -1;
    c.hint = ed.hint;
    c.r = checker.check_edge(samples[ed.a].q, samples[ed.b].q, &c.touched, &c.hint);
    // Self-collision never changes: checked once, and only for edges free in the map (the costly
    // mesh test is skipped for the many edges that wait in unknown space).
    if (c.r.status == Status::kFree && ed.self < 0)
      c.self = checker.motion_self_collision(samples[ed.a].q, samples[ed.b].q) ? 1 : 0;
  }

  void apply_edge(std::uint32_t e, Checked* c, UpdateStats& st) {
    auto& ed = edges[e];
    if (ed.state == EdgeState::kBlocked) return;
    const EdgeState before = ed.state;
    ++ed.epoch;
    if (!c) {  // an end is not a node
      ed.state = EdgeState::kInactive;
      if (before == EdgeState::kFree) ++st.edges_lost;
      return;
    }
    ++st.edges_checked;
    ed.hint = c->hint;
    switch (c->r.status) {
      case Status::kFree: ed.state = EdgeState::kFree; break;
      case Status::kUnknown:
        ed.state = EdgeState::kWaiting;
        ed.blocker = c->r.blocker_point_m;
        break;
      case Status::kOccupied: ed.state = EdgeState::kBlocked; break;
    }
    if (ed.state == EdgeState::kFree) {
      if (ed.self < 0 && c->self >= 0) {
        ed.self = c->self;
        ++st.self_checked;
        if (worker) worker->skip(e);
      }
      if (ed.self == 1) ed.state = EdgeState::kBlocked;
    }
    if (ed.state != EdgeState::kBlocked) watch(e | kEdgeBit, ed.epoch, c->touched);
    if (before == EdgeState::kFree && ed.state != EdgeState::kFree) ++st.edges_lost;
    if (before != EdgeState::kFree && ed.state == EdgeState::kFree) ++st.edges_freed;
  }

  // Checks the queued samples, then every edge the queue or a node change can affect. The checks
  // run in parallel; their results are applied in queue order (the outcome does not depend on
  // the threads).
  void process(std::vector<std::uint32_t>& sample_queue, std::vector<std::uint32_t>& edge_queue,
               UpdateStats& st, Clock::time_point deadline = Clock::time_point::max(), bool with_deferred = false) {
    absorb_self();
    if (with_deferred) take_deferred(deferred_samples, sample_stamp, sample_queue);
    // Samples: every node (a change may have taken its freedom) whatever the time; then the
    // waiting ones, in chunks until half the time left (the edges they free need the rest): a
    // scan that opened much space fired 1,462 sample checks, 0.51 s. A waiting sample left over
    // stays waiting (not a node: nothing uses it) in `deferred_samples`.
    std::vector<std::uint32_t> live, waiting;
    for (std::uint32_t i : sample_queue) {
      if (samples[i].state == SampleState::kNode) live.push_back(i);
      else if (samples[i].state != SampleState::kDropped) waiting.push_back(i);
    }
    const std::size_t nodes = live.size();
    live.insert(live.end(), waiting.begin(), waiting.end());
    const auto now = clock.now();
    const auto samples_deadline = deadline == Clock::time_point::max() ? deadline : now + (deadline - now) / 2;
    constexpr std::size_t kChunk = 32;  // ~10 ms of checks on two threads
    std::size_t sampled = 0;
    while (sampled < live.size() && (sampled < nodes || clock.now() < samples_deadline)) {
      const std::size_t n = sampled < nodes ? nodes - sampled : std::min(kChunk, live.size() - sampled);
      run_parallel(n, [&](std::size_t k) { compute_sample(live[sampled + k], checked[k]); });
      clock.charge(settings.work.sample_check_s, n);
      for (std::size_t k = 0; k < n; ++k) {
        const std::uint32_t i = live[sampled + k];
        const SampleState before = apply_sample(i, checked[k], st);
        const SampleState after = samples[i].state;
        if ((before == SampleState::kNode) != (after == SampleState::kNode)) {
          for (std::uint32_t e : samples[i].edges) {
            if (edge_stamp[e] != stamp) {
              edge_stamp[e] = stamp;
              edge_queue.push_back(e);
            }
          }
        }
      }
      sampled += n;
    }
    deferred_samples.insert(deferred_samples.end(), live.begin() + static_cast<std::ptrdiff_t>(sampled), live.end());
    st.samples_deferred = live.size() - sampled;
    // Then what earlier rounds had no time for (after this round's own: nearer the sensor).
    if (with_deferred) take_deferred(deferred, edge_stamp, edge_queue);
    // Edges: those no longer checkable become inactive; free ones (a change may have blocked
    // them) are checked first, the rest after them, in chunks until the deadline. A free edge
    // left is demoted (inactive: not free until checked); what is left waits in `deferred`.
    live.clear();
    std::vector<std::uint32_t> rest;
    for (const std::uint32_t e : edge_queue) {
      if (!edge_checkable(e)) apply_edge(e, nullptr, st);
      else if (edges[e].state == EdgeState::kFree) live.push_back(e);
      else rest.push_back(e);
    }
    const auto checks_start = Clock::now();
    const std::size_t free_done = check_until(live, deadline, st);
    st.free_edges_checked += free_done;
    for (std::size_t k = free_done; k < live.size(); ++k) demote_untested(live[k], st);
    const std::size_t done = free_done < live.size() ? 0 : check_until(rest, deadline, st);
    st.edge_checks_s += std::chrono::duration<double>(Clock::now() - checks_start).count();
    deferred.insert(deferred.end(), rest.begin() + static_cast<std::ptrdiff_t>(done), rest.end());
    st.edges_deferred = rest.size() - done;
  }

  // A free edge there was no time to check: not free until checked (a new epoch makes its watches
  // stale; the check re-registers them). It waits with the deferred.
  void demote_untested(std::uint32_t e, UpdateStats& st) {
    auto& ed = edges[e];
    ++ed.epoch;
    ed.state = EdgeState::kInactive;
    ++st.edges_lost;
    ++st.free_edges_untested;
    deferred.push_back(e);
  }

  // Checks edges[queue[0..]] in chunks until the deadline (at least one chunk); returns how many.
  std::size_t check_until(const std::vector<std::uint32_t>& queue, Clock::time_point deadline, UpdateStats& st) {
    constexpr std::size_t kChunk = 16;  // ~5 ms of checks: the deadline overruns by little
    std::size_t done = 0;
    for (; done < queue.size() && (done == 0 || clock.now() < deadline); done += kChunk) {
      const std::size_t n = std::min(kChunk, queue.size() - done);
      run_parallel(n, [&](std::size_t k) { compute_edge(queue[done + k], checked[k]); });
      clock.charge(settings.work.edge_check_s, n);
      for (std::size_t k = 0; k < n; ++k) apply_edge(queue[done + k], &checked[k], st);
    }
    return std::min(done, queue.size());
  }

  // Moves the deferred items (`from`: samples or edges, `stamps` theirs) not queued yet this
  // round to the end of `queue`.
  void take_deferred(std::vector<std::uint32_t>& from, std::vector<std::uint32_t>& stamps,
                     std::vector<std::uint32_t>& queue) {
    for (const std::uint32_t i : from) {
      if (stamps[i] == stamp) continue;
      stamps[i] = stamp;
      queue.push_back(i);
    }
    from.clear();
  }

  void begin_round() {
    ++stamp;
    sample_stamp.resize(samples.size(), 0);
    edge_stamp.resize(edges.size(), 0);
  }

  void compute_components(std::vector<int>& comp, std::vector<std::size_t>& sizes) const {
    comp.assign(samples.size(), -1);
    sizes.clear();
    std::vector<std::uint32_t> stack;
    for (std::uint32_t i = 0; i < samples.size(); ++i) {
      if (samples[i].state != SampleState::kNode || comp[i] >= 0) continue;
      const int c = static_cast<int>(sizes.size());
      sizes.push_back(0);
      comp[i] = c;
      stack.push_back(i);
      while (!stack.empty()) {
        const std::uint32_t u = stack.back();
        stack.pop_back();
        ++sizes[static_cast<std::size_t>(c)];
        for (std::uint32_t e : samples[u].edges) {
          const auto& ed = edges[e];
          if (ed.state != EdgeState::kFree) continue;
          const std::uint32_t v = ed.a == u ? ed.b : ed.a;
          if (comp[v] < 0) {
            comp[v] = c;
            stack.push_back(v);
          }
        }
      }
    }
  }

  bool motion_free(const Joints& a, const Joints& b) const {
    clock.charge(settings.work.motion_check_s);
    if (checker.check_motion(a, b, nullptr).status != Status::kFree) return false;
    return !checker.motion_self_collision(a, b);
  }

  // Free connections from q to nodes, preferring distinct components: (node, cost).
  std::vector<std::pair<std::uint32_t, double>> connect(const Joints& q, const std::vector<int>& comp,
                                                        Clock::time_point deadline, bool& timed_out) const {
    std::vector<std::pair<std::uint32_t, double>> out;
    std::vector<int> seen;
    for (std::uint32_t s : nearest(q, settings.connect_tries)) {
      if (clock.now() > deadline) {
        timed_out = true;
        break;
      }
      if (samples[s].state != SampleState::kNode) continue;
      if (std::find(seen.begin(), seen.end(), comp[s]) != seen.end()) continue;
      const double d = (q - samples[s].q).norm();
      if (d > settings.max_edge_rad) continue;
      if (!motion_free(q, samples[s].q)) continue;
      out.emplace_back(s, d);
      seen.push_back(comp[s]);
      if (out.size() >= settings.connect_max) break;
    }
    return out;
  }
};

Roadmap::Roadmap(const WorkspaceChecker& checker, const Joints& lower_rad, const Joints& upper_rad,
                 RoadmapSettings settings, const WorkClock& clock)
    : impl_(std::make_unique<Impl>(checker, lower_rad, upper_rad, settings, clock)) {}

Roadmap::~Roadmap() = default;

UpdateStats Roadmap::initialize() {
  auto& m = *impl_;
  const auto t0 = Clock::now();
  UpdateStats st;
  ompl::RNG rng(m.settings.seed);
  if (m.worker) m.worker->stop();
  m.samples.clear();
  m.edges.clear();
  m.nn.clear();
  for (auto& w : m.watchers) w.clear();
  m.watch_count = 0;
  m.samples.reserve(m.settings.sample_count);
  std::vector<std::uint32_t> ids;
  while (m.samples.size() < m.settings.sample_count) {
    SampleData s;
    for (int j = 0; j < 6; ++j) s.q[j] = rng.uniformReal(m.lower[j], m.upper[j]);
    // Self-collision never changes: such samples are never placed.
    if (m.checker.self_collision(s.q)) continue;
    ids.push_back(static_cast<std::uint32_t>(m.samples.size()));
    m.samples.push_back(std::move(s));
  }
  m.nn.add(ids);
  for (std::uint32_t i : ids) m.link_neighbours(i);
  st = rebuild();
  m.queue_self(0);
  st.seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  return st;
}

UpdateStats Roadmap::rebuild() {
  auto& m = *impl_;
  const auto t0 = Clock::now();
  UpdateStats st;
  for (auto& w : m.watchers) w.clear();
  m.watch_count = 0;
  m.deferred.clear();  // every sample and edge is queued below
  m.deferred_samples.clear();
  m.begin_round();
  std::vector<std::uint32_t> sq(m.samples.size());
  for (std::uint32_t i = 0; i < sq.size(); ++i) sq[i] = i;
  std::vector<std::uint32_t> eq(m.edges.size());
  for (std::uint32_t e = 0; e < eq.size(); ++e) {
    eq[e] = e;
    m.edge_stamp[e] = m.stamp;
  }
  // Every edge is queued: process() then skips nothing and adds nothing twice.
  for (auto& s : m.samples)
    if (s.state != SampleState::kDropped) s.state = SampleState::kWaiting;
  for (auto& e : m.edges)
    if (e.state != EdgeState::kBlocked) e.state = EdgeState::kInactive;
  m.process(sq, eq, st);
  st.seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  return st;
}

UpdateStats Roadmap::update(const BrickChange& change) {
  auto& m = *impl_;
  const auto t0 = Clock::now();
  const auto w0 = m.clock.now();  // the budget's start (t0 times the update)
  UpdateStats st;
  if (m.worker) m.worker->pause(true);  // the update may use both cores
  m.absorb_self();
  m.begin_round();
  std::vector<std::uint32_t> sq, eq;
  std::vector<std::pair<std::uint32_t, BrickId>> suspects;  // free items in lost-free bricks
  auto scan = [&](BrickId b, bool lost_free) {
    if (b >= m.watchers.size()) return;
    auto& list = m.watchers[b];
    st.watches_scanned += list.size();
    std::size_t keep = 0;
    for (const Watch& w : list) {
      const bool is_edge = (w.item & kEdgeBit) != 0;
      const std::uint32_t id = w.item & ~kEdgeBit;
      const bool stale = m.watch_stale(w);
      bool fire;
      if (is_edge) {
        const auto& ed = m.edges[id];
        if (!stale && lost_free && ed.state == EdgeState::kFree) {
          suspects.emplace_back(w.item, b);  // tested below; the entry stays
          list[keep++] = w;
          continue;
        }
        fire = !stale && ed.state == EdgeState::kWaiting;
        if (fire && m.edge_stamp[id] != m.stamp) {
          m.edge_stamp[id] = m.stamp;
          eq.push_back(id);
        }
      } else {
        const auto& s = m.samples[id];
        if (!stale && lost_free && s.state == SampleState::kNode) {
          suspects.emplace_back(w.item, b);
          list[keep++] = w;
          continue;
        }
        fire = !stale && s.state == SampleState::kWaiting;
        if (fire && m.sample_stamp[id] != m.stamp) {
          m.sample_stamp[id] = m.stamp;
          sq.push_back(id);
        }
      }
      // A fired item re-registers with a new epoch: drop its old entry now.
      if (!stale && !fire) list[keep++] = w;
    }
    m.watch_count -= list.size() - keep;
    list.resize(keep);
  };
  // Bricks that lost free voxels fire free items as well as waiting ones.
  for (BrickId b : change.lost_free) scan(b, true);
  for (BrickId b : change.changed) scan(b, false);
  // Free items near voxels that stopped being free: test against those voxels only.
  std::sort(suspects.begin(), suspects.end());
  suspects.erase(std::unique(suspects.begin(), suspects.end()), suspects.end());
  std::vector<std::pair<std::size_t, std::size_t>> ranges;  // per suspect item: its entries in `suspects`
  for (std::size_t i = 0; i < suspects.size();) {
    std::size_t j = i;
    while (j < suspects.size() && suspects[j].first == suspects[i].first) ++j;
    ranges.emplace_back(i, j);
    i = j;
  }
  st.free_items_suspect = ranges.size();
  const auto deadline = m.settings.update_budget_s > 0.0 ? w0 + WorkClock::seconds(m.settings.update_budget_s)
                                                         : Clock::time_point::max();
  // The tests take half the budget at most (up to 39,000 of them took 0.3 s late in a bunny run).
  // A free edge left untested is unused until it is checked again (kNotTested below).
  const auto test_deadline = m.settings.update_budget_s > 0.0 ? w0 + (deadline - w0) / 2 : deadline;
  constexpr std::uint8_t kTouched = 1, kNotTested = 2;
  std::vector<std::uint8_t> fire(ranges.size(), kTouched);
  // Without the voxel list (a change built by hand) every suspect is fully re-checked.
  if (!change.lost_voxels.empty()) {
    const auto tests_start = m.clock.now();
    m.run_parallel(ranges.size(), [&](std::size_t k) {
      if (m.clock.past(test_deadline, tests_start, k, m.settings.work.suspect_test_s)) {
        fire[k] = kNotTested;
        return;
      }
      thread_local std::vector<Eigen::Vector3f> voxels;
      voxels.clear();
      for (std::size_t i = ranges[k].first; i < ranges[k].second; ++i) {
        const BrickId b = suspects[i].second;
        auto it = std::lower_bound(change.lost_voxels.begin(), change.lost_voxels.end(), b,
                                   [](const auto& v, BrickId x) { return v.first < x; });
        for (; it != change.lost_voxels.end() && it->first == b; ++it) voxels.push_back(it->second);
      }
      const std::uint32_t item = suspects[ranges[k].first].first;
      const std::uint32_t id = item & ~kEdgeBit;
      if ((item & kEdgeBit) != 0) {
        const auto& ed = m.edges[id];
        fire[k] = m.checker.motion_touches(m.samples[ed.a].q, m.samples[ed.b].q, voxels) ? 1 : 0;
      } else {
        fire[k] = m.checker.config_touches(m.samples[id].q, voxels) ? 1 : 0;
      }
    });
    m.clock.charge(m.settings.work.suspect_test_s,
                   static_cast<std::size_t>(std::count_if(fire.begin(), fire.end(), [](std::uint8_t f) { return f != kNotTested; })));
  }
  for (std::size_t k = 0; k < ranges.size(); ++k) {
    if (!fire[k]) continue;
    const std::uint32_t item = suspects[ranges[k].first].first;
    const std::uint32_t id = item & ~kEdgeBit;
    if ((item & kEdgeBit) != 0 && fire[k] == kNotTested && m.edge_stamp[id] != m.stamp) {
      m.demote_untested(id, st);
    } else if ((item & kEdgeBit) != 0) {
      if (m.edge_stamp[id] != m.stamp) {
        m.edge_stamp[id] = m.stamp;
        eq.push_back(id);
      }
    } else if (m.sample_stamp[id] != m.stamp) {
      m.sample_stamp[id] = m.stamp;
      sq.push_back(id);
    }
  }
  st.triage_s = std::chrono::duration<double>(Clock::now() - t0).count();
  m.process(sq, eq, st, deadline, true);  // (the demoted edges are among its deferred)
  st.watches = m.watch_count;
  if (m.worker) m.worker->pause(false);
  st.seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  st.work_s = std::chrono::duration<double>(m.clock.now() - w0).count();
  return st;
}

UpdateStats Roadmap::work_deferred(Clock::time_point deadline) {
  auto& m = *impl_;
  const auto t0 = Clock::now();
  const auto w0 = m.clock.now();
  UpdateStats st;
  m.compact_watches_if_grown();  // off the critical path too (the arm is moving)
  if (!m.deferred.empty() || !m.deferred_samples.empty()) {
    if (m.worker) m.worker->pause(true);
    m.begin_round();
    std::vector<std::uint32_t> sq, eq;
    m.process(sq, eq, st, deadline, true);  // (absorbs the background self-checks first)
    if (m.worker) m.worker->pause(false);
  }
  st.watches = m.watch_count;
  st.seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  st.work_s = std::chrono::duration<double>(m.clock.now() - w0).count();
  return st;
}

std::size_t Roadmap::deferred_edges() const { return impl_->deferred.size(); }
std::size_t Roadmap::deferred_samples() const { return impl_->deferred_samples.size(); }

std::size_t Roadmap::add_sample(const Joints& q) { return add_samples(std::span<const Joints>(&q, 1)).first; }

std::pair<std::size_t, std::size_t> Roadmap::add_samples(std::span<const Joints> qs) {
  auto& m = *impl_;
  const auto first = static_cast<std::uint32_t>(m.samples.size());
  for (const auto& q : qs) {
    SampleData s;
    s.q = q;
    if (m.checker.self_collision(q)) s.state = SampleState::kDropped;
    m.samples.push_back(std::move(s));
  }
  const auto last = static_cast<std::uint32_t>(m.samples.size());
  std::vector<std::uint32_t> ids;
  for (std::uint32_t i = first; i < last; ++i) ids.push_back(i);
  m.nn.add(ids);
  const std::size_t first_edge = m.edges.size();
  for (std::uint32_t i = first; i < last; ++i) m.link_neighbours(i);
  m.clock.charge(m.settings.work.sample_add_s, last - first);
  UpdateStats st;
  m.begin_round();
  std::vector<std::uint32_t> sq, eq;
  for (std::uint32_t i = first; i < last; ++i)
    if (m.samples[i].state != SampleState::kDropped) sq.push_back(i);
  // New edges are checked once (process() would queue them again when an end becomes a node:
  // the stamps prevent it).
  for (std::size_t e = first_edge; e < m.edges.size(); ++e) {
    m.edge_stamp[e] = m.stamp;
    eq.push_back(static_cast<std::uint32_t>(e));
  }
  m.absorb_self();
  m.process(sq, eq, st);
  m.queue_self(first_edge);
  return {first, last};
}

std::expected<QueryResult, QueryFailure> Roadmap::query(const Joints& start, std::span<const Joints> goals,
                                                        Clock::time_point deadline) const {
  const auto& m = *impl_;
  if (m.checker.check_config(start, nullptr).status != Status::kFree || m.checker.self_collision(start))
    return std::unexpected(QueryFailure::kStartNotFree);
  if (goals.empty()) return std::unexpected(QueryFailure::kGoalsNotConnected);

  // A direct free motion needs no roadmap. Each test is a whole motion's check (up to 24 goals):
  // the deadline is watched between them.
  for (std::size_t g = 0; g < goals.size(); ++g) {
    if (g > 0 && m.clock.now() > deadline) return std::unexpected(QueryFailure::kTimeout);
    if ((goals[g] - start).norm() <= m.settings.max_edge_rad && m.motion_free(start, goals[g])) {
      QueryResult r;
      r.path = {start, goals[g]};
      r.goal_index = g;
      r.length_rad = (goals[g] - start).norm();
      return r;
    }
  }
  if (m.clock.now() > deadline) return std::unexpected(QueryFailure::kTimeout);

  std::vector<int> comp;
  std::vector<std::size_t> sizes;
  m.compute_components(comp, sizes);
  bool timed_out = false;
  const auto from_start = m.connect(start, comp, deadline, timed_out);
  if (timed_out) return std::unexpected(QueryFailure::kTimeout);
  if (from_start.empty()) return std::unexpected(QueryFailure::kStartNotConnected);
  std::vector<char> start_comp(sizes.size(), 0);
  for (const auto& [n, c] : from_start) start_comp[static_cast<std::size_t>(comp[n])] = 1;

  // Goal connections: only into components the start reaches (others cannot help).
  const std::uint32_t n = static_cast<std::uint32_t>(m.samples.size());
  std::vector<std::vector<std::pair<std::size_t, double>>> to_goal(n);  // node -> (goal, cost)
  bool any_goal_connection = false, any_reachable = false;
  for (std::size_t g = 0; g < goals.size(); ++g) {
    for (const auto& [node, cost] : m.connect(goals[g], comp, deadline, timed_out)) {
      any_goal_connection = true;
      if (!start_comp[static_cast<std::size_t>(comp[node])]) continue;
      any_reachable = true;
      to_goal[node].emplace_back(g, cost);
    }
    if (timed_out) return std::unexpected(QueryFailure::kTimeout);
  }
  if (!any_goal_connection) return std::unexpected(QueryFailure::kGoalsNotConnected);
  if (!any_reachable) return std::unexpected(QueryFailure::kNoPath);

  // A* over free edges; the terminal is reached through any node's goal connection.
  auto h = [&](std::uint32_t u) {
    double best = std::numeric_limits<double>::infinity();
    for (const auto& q : goals) best = std::min(best, (m.samples[u].q - q).norm());
    return best;
  };
  constexpr double kInf = std::numeric_limits<double>::infinity();
  std::vector<double> g_cost(n, kInf);
  std::vector<std::uint32_t> parent(n, kQueryId);
  using Item = std::pair<double, std::uint32_t>;
  std::priority_queue<Item, std::vector<Item>, std::greater<>> open;
  for (const auto& [node, cost] : from_start) {
    g_cost[node] = cost;
    open.emplace(cost + h(node), node);
  }
  double best_total = kInf;
  std::uint32_t best_node = kQueryId;
  std::size_t best_goal = 0;
  double best_goal_cost = 0.0;
  std::size_t expanded = 0;
  while (!open.empty()) {
    const auto [f, u] = open.top();
    open.pop();
    if (f >= best_total) break;
    if (f > g_cost[u] + h(u) + 1e-12) continue;  // stale entry
    if ((++expanded & 255u) == 0) {
      m.clock.charge(m.settings.work.expansions_s);
      if (m.clock.now() > deadline) return std::unexpected(QueryFailure::kTimeout);
    }
    for (const auto& [goal, cost] : to_goal[u]) {
      if (g_cost[u] + cost < best_total) {
        best_total = g_cost[u] + cost;
        best_node = u;
        best_goal = goal;
        best_goal_cost = cost;
      }
    }
    for (std::uint32_t e : m.samples[u].edges) {
      const auto& ed = m.edges[e];
      if (ed.state != EdgeState::kFree) continue;
      const std::uint32_t v = ed.a == u ? ed.b : ed.a;
      const double c = g_cost[u] + ed.length;
      if (c < g_cost[v]) {
        g_cost[v] = c;
        parent[v] = u;
        open.emplace(c + h(v), v);
      }
    }
  }
  if (best_node == kQueryId) return std::unexpected(QueryFailure::kNoPath);
  QueryResult r;
  r.goal_index = best_goal;
  r.length_rad = best_total;
  r.path.push_back(goals[best_goal]);
  for (std::uint32_t u = best_node; u != kQueryId; u = parent[u]) r.path.push_back(m.samples[u].q);
  r.path.push_back(start);
  std::reverse(r.path.begin(), r.path.end());
  (void)best_goal_cost;
  return r;
}

std::vector<std::size_t> Roadmap::reachable_nodes(const Joints& start) const {
  const auto& m = *impl_;
  std::vector<std::size_t> out;
  if (m.checker.check_config(start, nullptr).status != Status::kFree) return out;
  std::vector<int> comp;
  std::vector<std::size_t> sizes;
  m.compute_components(comp, sizes);
  bool timed_out = false;
  std::vector<char> reach(sizes.size(), 0);
  for (const auto& [node, cost] : m.connect(start, comp, Clock::time_point::max(), timed_out))
    reach[static_cast<std::size_t>(comp[node])] = 1;
  for (std::size_t i = 0; i < m.samples.size(); ++i)
    if (comp[i] >= 0 && reach[static_cast<std::size_t>(comp[i])]) out.push_back(i);
  return out;
}

RoadmapStats Roadmap::stats() const {
  const auto& m = *impl_;
  RoadmapStats s;
  s.samples = m.samples.size();
  for (const auto& x : m.samples) {
    if (x.state == SampleState::kNode) ++s.nodes;
    else if (x.state == SampleState::kWaiting) ++s.waiting;
    else ++s.dropped;
  }
  s.edges = m.edges.size();
  const_cast<Impl&>(m).absorb_self();
  for (const auto& e : m.edges) {
    if (e.self < 0 && m.samples[e.a].state != SampleState::kDropped && m.samples[e.b].state != SampleState::kDropped)
      ++s.self_pending;
    switch (e.state) {
      case EdgeState::kFree: ++s.free_edges; break;
      case EdgeState::kWaiting: ++s.waiting_edges; break;
      case EdgeState::kBlocked: ++s.blocked_edges; break;
      case EdgeState::kInactive: ++s.inactive_edges; break;
    }
  }
  std::vector<int> comp;
  std::vector<std::size_t> sizes;
  m.compute_components(comp, sizes);
  s.components = sizes.size();
  s.watches = m.watch_count;
  return s;
}

const RoadmapSettings& Roadmap::settings() const { return impl_->settings; }
const WorkClock& Roadmap::clock() const { return impl_->clock; }
std::size_t Roadmap::sample_count() const { return impl_->samples.size(); }
const Joints& Roadmap::sample(std::size_t i) const { return impl_->samples[i].q; }
SampleState Roadmap::sample_state(std::size_t i) const { return impl_->samples[i].state; }
Eigen::Vector3f Roadmap::sample_blocker(std::size_t i) const { return impl_->samples[i].blocker; }
std::size_t Roadmap::edge_count() const { return impl_->edges.size(); }
std::pair<std::size_t, std::size_t> Roadmap::edge_ends(std::size_t e) const {
  return {impl_->edges[e].a, impl_->edges[e].b};
}
EdgeState Roadmap::edge_state(std::size_t e) const { return impl_->edges[e].state; }
Eigen::Vector3f Roadmap::edge_blocker(std::size_t e) const { return impl_->edges[e].blocker; }
std::span<const std::uint32_t> Roadmap::sample_edges(std::size_t i) const { return impl_->samples[i].edges; }
void Roadmap::components(std::vector<int>& component_of, std::vector<std::size_t>& sizes) const {
  impl_->compute_components(component_of, sizes);
}

}  // namespace vantage::motion
