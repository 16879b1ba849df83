#include <cstdio>
#include <chrono>
#include "sim_harness.hpp"
using namespace vantage; using namespace vantage::motion;
int main() {
  RoadmapSettings rs; rs.sample_count = 1500;
  test::SimHarness h("bunny", rs);
  h.scan_at(h.q_initial);
  auto t1 = std::chrono::steady_clock::now();
  for (int i = 0; i < 100; ++i) h.checker.check_config(h.q_initial, nullptr);
  auto t2 = std::chrono::steady_clock::now();
  std::printf("check_config free: %.3f us\n", std::chrono::duration<double>(t2-t1).count()*1e4);
  { std::vector<kinematics::Sphere> sp; auto a = std::chrono::steady_clock::now(); for (int i = 0; i < 100; ++i) h.robot.spheres(h.q_initial, sp);
    auto b = std::chrono::steady_clock::now(); std::printf("spheres(): %.3f us\n", std::chrono::duration<double>(b-a).count()*1e4); }
  Joints q = h.q_initial; q[5] += 0.3;
  t1 = std::chrono::steady_clock::now();
  auto r = h.checker.check_motion(h.q_initial, q, nullptr);
  t2 = std::chrono::steady_clock::now();
  std::printf("motion status %d samples %d in %.3f ms\n", int(r.status), h.checker.motion_samples(h.q_initial, q), std::chrono::duration<double>(t2-t1).count()*1e3);
  t1 = std::chrono::steady_clock::now();
  auto p = h.planner.plan_exploration(h.q_initial, {});
  t2 = std::chrono::steady_clock::now();
  std::printf("explore: %s in %.3f s; reach %zu\n", p.reason.c_str(), std::chrono::duration<double>(t2-t1).count(), h.roadmap.reachable_nodes(h.q_initial).size());
  auto T0 = h.arm.forward(h.q_initial);
  int k = 0;
  for (auto n : h.roadmap.reachable_nodes(h.q_initial)) {
    auto T = h.arm.forward(h.roadmap.sample(n));
    std::printf("cand %zu: dt %.3f dr %.3f unknown %zu\n", n, geometry::translation_distance(T, T0), geometry::rotation_angle(T, T0), h.replica.map().count_unknown_visible(T, h.scene.setup.sensor.spec, 16));
    if (++k > 12) break;
  }
  auto st = h.roadmap.stats();
  std::printf("nodes %zu free edges %zu waiting edges %zu blocked %zu comps %zu\n", st.nodes, st.free_edges, st.waiting_edges, st.blocked_edges, st.components);
}
// extra
