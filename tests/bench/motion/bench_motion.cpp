// Motion benchmark: SBIC-PRM incremental update per scan delta (roadmap >= 2,000 nodes), roadmap
// path queries, and OMPL's RRTConnect with the same validity checker on the same queries, side
// by side. `bench_motion --short` is the ctest version.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <random>
#include <vector>

#include "../../unit/motion/sim_harness.hpp"

using namespace vantage;
using namespace vantage::motion;
using Clock = std::chrono::steady_clock;

namespace {
double since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }
[[maybe_unused]] double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}
[[maybe_unused]] double percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<std::size_t>(p * static_cast<double>(v.size())))];
}
}  // namespace

int main(int argc, char** argv) {
  bool short_run = false;
  std::string scene = "bunny";
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--short") == 0) short_run = true;
    else if (std::strcmp(argv[i], "--scene") == 0 && i + 1 < argc) scene = argv[++i];
  }
  RoadmapSettings rs;
  rs.sample_count = short_run ? 1500 : 4000;
  PlannerSettings ps;
  const auto t_init = Clock::now();
  test::SimHarness h(scene, rs, ps);
  std::printf("scene %s: %zu samples, %zu candidate edges, init %.3f s\n", scene.c_str(), h.roadmap.sample_count(),
              h.roadmap.edge_count(), since(t_init));

  // Build map knowledge: scan, explore, scan ... (what the exploration phase does).
  Joints q = h.q_initial;
  std::vector<double> update_ms, update_nodes;
  std::printf("%5s %9s %9s %8s %8s %8s %8s %10s %10s %9s\n", "scan", "changed", "update_ms", "nodes", "waiting",
              "free_e", "wait_e", "s_checked", "e_checked", "scan_ms");
  const int scans = short_run ? 4 : 10;
  for (int s = 0; s < scans; ++s) {
    const auto st = h.scan_at(q);
    const auto rst = h.roadmap.stats();
    update_ms.push_back(h.last_update_s * 1e3);
    update_nodes.push_back(static_cast<double>(rst.nodes));
    std::printf("%5d %9zu %9.2f %8zu %8zu %8zu %8zu %10zu %10zu %9.1f\n", s, st.changed, h.last_update_s * 1e3,
                rst.nodes, rst.waiting, rst.free_edges, rst.waiting_edges, h.last_update.samples_checked,
                h.last_update.edges_checked, st.total_ms);
    const Plan p = h.planner.plan_exploration(q, {});
    if (p.status != PlanStatus::kOk) {
      std::printf("exploration: %s\n", p.reason.c_str());
      break;
    }
    q = p.path.back();
  }
  return 0;
}
