// Motion benchmark: SBIC-PRM incremental roadmap update after one scan's delta (roadmap of
// >= 2,000 nodes), roadmap path queries, and OMPL's RRTConnect with the same validity checker on
// the same queries, side by side with ratios. Map knowledge as in the planner tests: the robot's
// volumes at ground-truth-free configurations plus simulated scans.
//   bench_motion [--short] [--scene bunny|chair] [--updates-only] [--no-background] [--one-thread]
// (--no-background: edges' self-collision only on demand, inside the updates that need it;
// --one-thread: the re-check loop on the calling thread only).
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <random>
#include <thread>
#include <vector>

#include "../../unit/motion/sim_harness.hpp"
#include "vantage/arm_sim/world_collision.hpp"

using namespace vantage;
using namespace vantage::motion;
using Clock = std::chrono::steady_clock;

namespace {
double since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }
double pct(std::vector<double> v, double p) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<std::size_t>(p * static_cast<double>(v.size())))];
}
}  // namespace

int main(int argc, char** argv) {
  bool short_run = false, updates_only = false, background = true, one_thread = false;
  std::string scene = "bunny";
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--short") == 0) short_run = true;
    else if (std::strcmp(argv[i], "--updates-only") == 0) updates_only = true;
    else if (std::strcmp(argv[i], "--no-background") == 0) background = false;
    else if (std::strcmp(argv[i], "--one-thread") == 0) one_thread = true;
    else if (std::strcmp(argv[i], "--scene") == 0 && i + 1 < argc) scene = argv[++i];
  }
  RoadmapSettings rs;
  rs.sample_count = short_run ? 1500 : 3500;
  rs.background_self_checks = background;
  rs.threads = one_thread ? 1 : 2;
  test::SimHarness h(scene, rs);
  std::vector<std::string> names{h.scene.world.object.name};
  std::vector<geometry::TriangleMesh> meshes{h.scene.world.object.mesh_world};
  for (const auto& b : h.scene.world.obstacles) {
    meshes.push_back(b.mesh_world);
    names.push_back(b.name);
  }
  const arm_sim::WorldCollision truth(h.arm, meshes, names);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const auto& lim = h.arm.limits();
  auto random_free = [&] {
    for (;;) {
      Joints q;
      for (int j = 0; j < 6; ++j) q[j] = lim.lower_rad[j] + u(rng) * (lim.upper_rad[j] - lim.lower_rad[j]);
      if (!truth.in_collision(q) && !h.robot.self_collision(q)) return q;
    }
  };

  // Map knowledge: robot volumes at visited configurations (they join the roadmap), scans.
  std::vector<Joints> visited;
  for (int i = 0; i < (short_run ? 300 : 800); ++i) visited.push_back(random_free());
  h.seed_robot_volumes(visited);
  h.roadmap.add_samples(visited);
  for (int s = 0; s < (short_run ? 4 : 12); ++s) h.scan_at(visited[rng() % visited.size()]);
  auto st = h.roadmap.stats();
  // The edges' self-collision (map-independent) is the roadmap's offline part: let the background
  // thread finish it, as it does while a robot waits for its first scans (--no-background: never).
  const auto t_wait = Clock::now();
  const std::size_t pending = st.self_pending;
  while (background && st.self_pending > 0 && since(t_wait) < 120.0) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    st = h.roadmap.stats();
  }
  if (background)
    std::printf("self-collision precompute: %zu edges pending after setup, done %.1f s later (%zu left)\n", pending,
                since(t_wait), st.self_pending);
  std::printf("re-check threads: %zu\n", rs.threads);
  std::printf("scene %s: %zu samples, %zu nodes, %zu waiting, %zu edges, %zu free edges, %zu waiting edges, %zu watches\n",
              scene.c_str(), st.samples, st.nodes, st.waiting, st.edges, st.free_edges, st.waiting_edges, st.watches);

  // 1. Incremental update after one scan's delta, vs re-checking everything.
  std::printf("\n%-6s %10s %11s %9s %9s %9s %9s %9s\n", "scan", "changed", "update_ms", "s_check", "e_check", "self",
              "suspects", "nodes");
  std::vector<double> upd_ms;
  const int scans = short_run ? 3 : 10;
  for (int s = 0; s < scans; ++s) {
    const auto stats = h.scan_at(visited[rng() % visited.size()]);
    upd_ms.push_back(h.last_update_s * 1e3);
    std::printf("%-6d %10zu %11.2f %9zu %9zu %9zu %9zu %9zu\n", s, stats.changed, h.last_update_s * 1e3,
                h.last_update.samples_checked, h.last_update.edges_checked, h.last_update.self_checked,
                h.last_update.free_items_suspect, h.roadmap.stats().nodes);
  }
  st = h.roadmap.stats();
  if (updates_only) {
    std::printf("incremental update (%zu nodes): median %.2f ms, p90 %.2f ms, max %.2f ms\n", st.nodes, pct(upd_ms, 0.5),
                pct(upd_ms, 0.9), pct(upd_ms, 1.0));
    return 0;
  }
  double rebuild_ms = 0.0;
  if (!short_run) {  // the reference: re-checking every sample and edge of the same roadmap
    const auto t_rebuild = Clock::now();
    h.roadmap.rebuild();
    rebuild_ms = since(t_rebuild) * 1e3;
  }
  std::printf("incremental update (%zu nodes): median %.2f ms, p90 %.2f ms, max %.2f ms\n", st.nodes, pct(upd_ms, 0.5),
              pct(upd_ms, 0.9), pct(upd_ms, 1.0));
  if (!short_run)
    std::printf("full re-check of the same roadmap: %.1f ms; ratio full / incremental median %.1fx\n", rebuild_ms,
                rebuild_ms / std::max(1e-9, pct(upd_ms, 0.5)));

  // 2. Path queries between known-free configurations, roadmap vs RRTConnect (same checker).
  std::vector<std::size_t> nodes;
  for (std::size_t i = 0; i < h.roadmap.sample_count(); ++i)
    if (h.roadmap.sample_state(i) == SampleState::kNode) nodes.push_back(i);
  const int queries = short_run ? 10 : 100;
  std::vector<double> prm_ms, rrt_ms, prm_len, rrt_len;
  int prm_ok = 0, rrt_ok = 0, both = 0;
  for (int k = 0; k < queries; ++k) {
    const Joints a = h.roadmap.sample(nodes[rng() % nodes.size()]);
    const Joints b = h.roadmap.sample(nodes[rng() % nodes.size()]);
    const auto t0 = Clock::now();
    auto r = h.roadmap.query(a, std::span<const Joints>(&b, 1));
    const double tp = since(t0) * 1e3;
    const RrtResult rr = rrt_connect(h.checker, lim, a, b, 1.0, false);
    if (r) {
      ++prm_ok;
      prm_ms.push_back(tp);
    }
    if (rr.solved) {
      ++rrt_ok;
      rrt_ms.push_back(rr.seconds * 1e3);
    }
    if (r && rr.solved) {
      ++both;
      prm_len.push_back(path_length(r->path));
      rrt_len.push_back(rr.length_rad);
    }
  }
  double pl = 0, rl = 0;
  for (std::size_t i = 0; i < prm_len.size(); ++i) {
    pl += prm_len[i];
    rl += rrt_len[i];
  }
  std::printf("\n%d queries between roadmap nodes (raw paths, no smoothing)\n", queries);
  std::printf("%-22s %8s %12s %12s %16s\n", "planner", "solved", "median_ms", "p90_ms", "mean_len_rad(*)");
  std::printf("%-22s %8d %12.3f %12.3f %16.3f\n", "SBIC-PRM query", prm_ok, pct(prm_ms, 0.5), pct(prm_ms, 0.9),
              both ? pl / both : 0.0);
  std::printf("%-22s %8d %12.3f %12.3f %16.3f\n", "OMPL RRTConnect", rrt_ok, pct(rrt_ms, 0.5), pct(rrt_ms, 0.9),
              both ? rl / both : 0.0);
  if (prm_ok > 0 && both > 0)
    std::printf("ratios RRTConnect / SBIC-PRM: time %.1fx (median), path length %.2fx   (*) over the %d queries both solved\n",
                pct(rrt_ms, 0.5) / pct(prm_ms, 0.5), rl / pl, both);
  else
    std::printf("ratios: n/a (the roadmap solved %d of %d queries)\n", prm_ok, queries);
  return 0;
}
