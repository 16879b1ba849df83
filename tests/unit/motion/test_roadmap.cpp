// SBIC-PRM bookkeeping on a fake world: after any sequence of map deltas the incrementally
// updated roadmap has exactly the nodes and free edges of one rebuilt from scratch, re-checks
// far fewer items than a rebuild, and every query path is free.
#include <gtest/gtest.h>

#include <cstdio>
#include <limits>
#include <random>

#include "fake_world.hpp"

namespace vantage::motion::test {
namespace {

// Ground truth: a wall at x in [30, 33] with a window, plus a pillar.
Cell truth(int x, int y, int z) {
  if (x >= 30 && x <= 33 && !(y >= 26 && y <= 38 && z >= 26 && z <= 38)) return Cell::kOccupied;
  if (x >= 12 && x <= 16 && y >= 40 && y <= 46) return Cell::kOccupied;
  return Cell::kFree;
}

std::vector<std::pair<int, Cell>> reveal_ball(const FakeWorld& w, const Eigen::Vector3i& c, int r) {
  std::vector<std::pair<int, Cell>> out;
  for (int z = std::max(0, c.z() - r); z <= std::min(FakeWorld::kN - 1, c.z() + r); ++z)
    for (int y = std::max(0, c.y() - r); y <= std::min(FakeWorld::kN - 1, c.y() + r); ++y)
      for (int x = std::max(0, c.x() - r); x <= std::min(FakeWorld::kN - 1, c.x() + r); ++x) {
        if ((Eigen::Vector3i(x, y, z) - c).squaredNorm() > r * r) continue;
        const int i = FakeWorld::index(x, y, z);
        if (w.cells[i] == Cell::kUnknown) out.emplace_back(i, truth(x, y, z));
      }
  return out;
}

RoadmapSettings small_settings(std::uint32_t seed) {
  RoadmapSettings s;
  s.sample_count = 500;
  s.neighbours = 8;
  s.max_edge_rad = 0.9;
  s.seed = seed;
  return s;
}

const Joints kLower = (Joints() << -1, -1, -1, -1, 0, 0).finished();
const Joints kUpper = (Joints() << 1, 1, 1, 1, 0, 0).finished();

void expect_same_usable(const Roadmap& inc, const Roadmap& fresh) {
  ASSERT_EQ(inc.sample_count(), fresh.sample_count());
  ASSERT_EQ(inc.edge_count(), fresh.edge_count());
  for (std::size_t i = 0; i < inc.sample_count(); ++i)
    ASSERT_EQ(inc.sample_state(i) == SampleState::kNode, fresh.sample_state(i) == SampleState::kNode) << "sample " << i;
  for (std::size_t e = 0; e < inc.edge_count(); ++e)
    ASSERT_EQ(inc.edge_state(e) == EdgeState::kFree, fresh.edge_state(e) == EdgeState::kFree) << "edge " << e;
}

class RoadmapSeeds : public ::testing::TestWithParam<std::uint32_t> {};

TEST_P(RoadmapSeeds, IncrementalEqualsRebuildAndPathsAreFree) {
  const std::uint32_t seed = GetParam();
  FakeWorld world;
  std::mt19937 rng(seed);
  world.set(reveal_ball(world, {20, 32, 32}, 8));  // the robot's known start volume
  Roadmap inc(world, kLower, kUpper, small_settings(seed));
  inc.initialize();
  std::size_t incremental_checks = 0, rebuild_checks = 0;
  for (int step = 0; step < 12; ++step) {
    std::uniform_int_distribution<int> pos(6, 57);
    auto changes = reveal_ball(world, {pos(rng), pos(rng), pos(rng)}, 12);
    if (step % 4 == 3) {  // a new obstacle where space was free: free -> occupied
      for (int k = 0; k < 40; ++k) {
        const int i = std::uniform_int_distribution<int>(0, int(world.cells.size()) - 1)(rng);
        if (world.cells[i] == Cell::kFree) changes.emplace_back(i, Cell::kOccupied);
      }
    }
    const BrickChange change = world.set(changes);
    const std::size_t before = world.checks;
    const UpdateStats st = inc.update(change);
    incremental_checks += world.checks - before;
    EXPECT_LE(st.samples_checked, inc.sample_count());

    Roadmap fresh(world, kLower, kUpper, small_settings(seed));
    const std::size_t before_fresh = world.checks;
    fresh.initialize();
    rebuild_checks += world.checks - before_fresh;
    expect_same_usable(inc, fresh);
    if (HasFatalFailure()) return;
  }
  const RoadmapStats stats = inc.stats();
  EXPECT_GT(stats.nodes, 50u);
  EXPECT_GT(stats.free_edges, 50u);
  EXPECT_LT(incremental_checks, rebuild_checks / 2) << "the update re-checked too much";

  // Queries between nodes of one component succeed, and every segment is free.
  std::vector<int> comp;
  std::vector<std::size_t> sizes;
  inc.components(comp, sizes);
  std::vector<std::size_t> nodes;
  for (std::size_t i = 0; i < inc.sample_count(); ++i)
    if (inc.sample_state(i) == SampleState::kNode) nodes.push_back(i);
  int same = 0, ok = 0;
  for (int k = 0; k < 40; ++k) {
    const std::size_t a = nodes[rng() % nodes.size()], b = nodes[rng() % nodes.size()];
    const Joints goal = inc.sample(b);
    auto r = inc.query(inc.sample(a), std::span<const Joints>(&goal, 1));
    if (comp[a] == comp[b]) {
      ++same;
      EXPECT_TRUE(r.has_value()) << "nodes " << a << " and " << b << " share a component";
    }
    if (!r) continue;
    ++ok;
    EXPECT_LT((r->path.front() - inc.sample(a)).norm(), 1e-12);
    EXPECT_LT((r->path.back() - goal).norm(), 1e-12);
    for (std::size_t s = 1; s < r->path.size(); ++s) {
      EXPECT_EQ(world.check_motion(r->path[s - 1], r->path[s], nullptr).status, Status::kFree);
      EXPECT_FALSE(world.motion_self_collision(r->path[s - 1], r->path[s]));
    }
  }
  EXPECT_GT(same, 0);
  EXPECT_GE(ok, same);
}

// With an update budget too short for all checks, an update leaves waiting samples and edges for
// later: every node is a node in the rebuild and every free edge is free there too (deferred work
// is never usable), and once the deferred work is done the roadmap equals the rebuild.
TEST_P(RoadmapSeeds, DeferredEdgeChecksAreNeverUsedAndCatchUpToTheRebuild) {
  const std::uint32_t seed = GetParam();
  // 1 ns: every update is cut short at once; 0.2 ms: some checks fit, so free edges the change
  // touched are checked first and those left over are demoted (timing decides which: the
  // invariants below hold either way).
  std::size_t deferred = 0, samples_deferred = 0, untested = 0;
  for (const double budget : {1e-9, 2e-4}) {
    FakeWorld world;
    std::mt19937 rng(seed);
    world.set(reveal_ball(world, {20, 32, 32}, 8));
    RoadmapSettings budgeted = small_settings(seed);
    budgeted.update_budget_s = budget;
    budgeted.watch_compaction_slack = 0;  // every work_deferred() compacts the brick index
    Roadmap inc(world, kLower, kUpper, budgeted);
    inc.initialize();
    RoadmapSettings never_compacted = budgeted;
    never_compacted.watch_compaction_slack = std::numeric_limits<std::size_t>::max() / 4;
    Roadmap lazy(world, kLower, kUpper, never_compacted);
    lazy.initialize();
    std::size_t compacted_away = 0;
    for (int step = 0; step < 8; ++step) {
      std::uniform_int_distribution<int> pos(6, 57);
      auto changes = reveal_ball(world, {pos(rng), pos(rng), pos(rng)}, 12);
      if (step % 4 == 3) {
        for (int k = 0; k < 40; ++k) {
          const int i = std::uniform_int_distribution<int>(0, int(world.cells.size()) - 1)(rng);
          if (world.cells[i] == Cell::kFree) changes.emplace_back(i, Cell::kOccupied);
        }
      }
      const BrickChange change = world.set(changes);
      const UpdateStats st = inc.update(change);
      lazy.update(change);
      deferred += st.edges_deferred;
      samples_deferred += st.samples_deferred;
      untested += st.free_edges_untested;
      Roadmap fresh(world, kLower, kUpper, small_settings(seed));
      fresh.initialize();
      for (std::size_t i = 0; i < inc.sample_count(); ++i)
        if (inc.sample_state(i) == SampleState::kNode) {
          ASSERT_EQ(fresh.sample_state(i), SampleState::kNode) << "sample " << i;
        }
      for (std::size_t e = 0; e < inc.edge_count(); ++e)
        if (inc.edge_state(e) == EdgeState::kFree) {
          ASSERT_EQ(fresh.edge_state(e), EdgeState::kFree) << "edge " << e;
        }
      if (step % 2 == 1) {  // the arm moved: the backlog is worked off
        const UpdateStats worked = inc.work_deferred();
        EXPECT_EQ(inc.deferred_edges(), 0u);
        EXPECT_EQ(inc.deferred_samples(), 0u);
        EXPECT_EQ(worked.watches, inc.stats().watches);
        lazy.work_deferred();
        expect_same_usable(lazy, fresh);
        ASSERT_LE(inc.stats().watches, lazy.stats().watches);
        compacted_away += lazy.stats().watches - inc.stats().watches;
        expect_same_usable(inc, fresh);
        if (HasFatalFailure()) return;
      }
    }
    // The compacted index never held more entries and answered the same (expect_same_usable
    // above); whether stale entries arise at all depends on the seed (3 of 5 here).
    std::printf("seed %u, budget %g s: %zu stale watch entries compacted away\n", seed, budget, compacted_away);
  }
  // Over both budgets (the shortest leaves every waiting sample for later, and with them the
  // edges they would free): each kind of deferred work arose.
  EXPECT_GT(deferred, 0u) << "the budget never cut an update short: nothing was tested";
  EXPECT_GT(samples_deferred, 0u) << "no waiting sample was left for later: that path was not tested";
  EXPECT_GT(untested, 0u) << "no free edge near a lost voxel was left untested: that path was not tested";
}

INSTANTIATE_TEST_SUITE_P(Seeds, RoadmapSeeds, ::testing::Values(1u, 2u, 3u, 4u, 5u));

TEST(Roadmap, StartInUnknownIsRejected) {
  FakeWorld world;
  Roadmap r(world, kLower, kUpper, small_settings(1));
  r.initialize();
  const Joints start = Joints::Zero();
  const Joints goal = (Joints() << 0.2, 0, 0, 0, 0, 0).finished();
  auto res = r.query(start, std::span<const Joints>(&goal, 1));
  ASSERT_FALSE(res.has_value());
  EXPECT_EQ(res.error(), QueryFailure::kStartNotFree);
  EXPECT_EQ(r.stats().nodes, 0u);
}

TEST(Roadmap, AddedSampleBecomesNodeAndConnects) {
  FakeWorld world;
  world.set(reveal_ball(world, {20, 32, 32}, 14));
  Roadmap r(world, kLower, kUpper, small_settings(3));
  r.initialize();
  const std::size_t nodes = r.stats().nodes;
  const Joints q = (Joints() << (20.0 - 32.0) / 26.0, 0.0, 0.0, 0.0, 0.0, 0.0).finished();
  const std::size_t id = r.add_sample(q);
  EXPECT_EQ(r.sample_state(id), SampleState::kNode);
  EXPECT_EQ(r.stats().nodes, nodes + 1);
  bool any_free = false;
  for (std::uint32_t e : r.sample_edges(id)) any_free |= r.edge_state(e) == EdgeState::kFree;
  EXPECT_TRUE(any_free);
}

}  // namespace
}  // namespace vantage::motion::test
