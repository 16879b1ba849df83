// The paper's NBV search over the full viewpoint space (4 x 32^4 = 4.19 M viewpoints) against a
// brute-force reference (for each viewpoint, each target: observation cone, range, gaze cone and a
// ray cast from the viewpoint through the map with map::OccupancyMap::segment) on a random subset
// of viewpoints. Prints both times, the extrapolated ratio, and the count agreement on the subset.
// `--short` runs a small configuration for ctest and fails (exit 1) on any unexplained difference.
#include <algorithm>
#include <ctime>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <numeric>
#include <random>
#include <string>
#include <vector>

#include "vantage/map/occupancy_map.hpp"
#include "vantage/nbv/search.hpp"

using namespace vantage;
using Clock = std::chrono::steady_clock;

namespace {

double cpu_ms() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) * 1e3 + static_cast<double>(ts.tv_nsec) * 1e-6;
}

double ms(Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double, std::milli>(b - a).count(); }

Eigen::Vector3d random_unit(std::mt19937& rng) {
  std::normal_distribution<double> g;
  return Eigen::Vector3d(g(rng), g(rng), g(rng)).normalized();
}

// A tabletop workspace in the paper's 256^3 grid at 1 cm: table top (occupied), an object made of
// a ball and a box on it, a post (an obstacle), known free air above the table, unknown below it
// and in a shadow behind the object.
struct Scene {
  map::OccupancyMap map;
  Eigen::Vector3d roi_center{0.0, 0.0, 0.55};
  std::vector<Eigen::Vector3d> surface;  // points on the object's surface with outward normals
  std::vector<Eigen::Vector3d> normals;
};

Scene make_scene(std::uint32_t seed) {
  Scene s;
  const map::GridSpec spec = s.map.spec();  // origin (-1.28, -1.28, 0), 256^3, 1 cm
  const auto occ = map::Occupancy::kOccupied, fr = map::Occupancy::kFree, un = map::Occupancy::kUnknown;
  const Eigen::Vector3d ball_c(0.0, 0.0, 0.58);
  const double ball_r = 0.09;
  for (int z = 0; z < spec.dims.z(); ++z)
    for (int y = 0; y < spec.dims.y(); ++y)
      for (int x = 0; x < spec.dims.x(); ++x) {
        const Eigen::Vector3i k(x, y, z);
        const Eigen::Vector3d c = spec.center(k);
        map::Occupancy st = c.z() < 0.45 ? un : fr;
        if (c.z() >= 0.44 && c.z() < 0.46 && std::abs(c.x()) < 0.6 && std::abs(c.y()) < 0.6) st = occ;     // table
        if ((c - ball_c).norm() < ball_r) st = occ;                                                       // ball
        if (std::abs(c.x() - 0.12) < 0.04 && std::abs(c.y()) < 0.06 && c.z() > 0.46 && c.z() < 0.56) st = occ;  // box
        if (std::abs(c.x() + 0.35) < 0.02 && std::abs(c.y() - 0.2) < 0.02 && c.z() > 0.46 && c.z() < 1.1) st = occ;  // post
        if (c.x() < -0.1 && c.x() > -0.3 && std::abs(c.y()) < 0.1 && c.z() > 0.46 && c.z() < 0.6) st = un;  // shadow
        if (st != un) s.map.set_state(spec.index(k), st);
      }
  s.map.set_version(1);
  std::mt19937 rng(seed);
  for (int i = 0; i < 20000; ++i) {
    Eigen::Vector3d n = random_unit(rng);
    if (n.z() < -0.3) n.z() = -n.z();  // the table hides the underside
    s.surface.push_back(ball_c + n * (ball_r + 0.006));
    s.normals.push_back(n);
  }
  return s;
}

std::vector<nbv::SearchTarget> make_targets(const Scene& s, int n, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::vector<nbv::SearchTarget> t;
  for (int i = 0; i < n; ++i) {
    const std::size_t k = rng() % s.surface.size();
    t.push_back({s.surface[k], (s.normals[k] + 0.4 * random_unit(rng)).normalized()});  // PCA-like noise
  }
  return t;
}

}  // namespace

int main(int argc, char** argv) {
  bool short_run = false;
  int threads = 0;
  bool no_occlusion = false;  // profiling aid: the counting alone
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--short")) short_run = true;
    else if (!std::strcmp(argv[i], "--no-occlusion")) no_occlusion = true;
    else if (!std::strcmp(argv[i], "--threads") && i + 1 < argc) threads = std::atoi(argv[++i]);
  }
  std::vector<int> target_counts = short_run ? std::vector<int>{150} : std::vector<int>{150, 2000};
  int reps = short_run ? 1 : 5;
  for (int i = 1; i + 1 < argc; ++i) {
    if (!std::strcmp(argv[i], "--targets")) target_counts = {std::atoi(argv[i + 1])};
    if (!std::strcmp(argv[i], "--reps")) reps = std::max(1, std::atoi(argv[i + 1]));
  }

  auto t0 = Clock::now();
  Scene scene = make_scene(42);
  nbv::ViewpointSpaceSettings vs;  // 4 spheres x 32 x 32 x 32 x 32
  nbv::ViewpointSpace space(scene.roi_center, vs);
  nbv::SearchSettings ss;
  ss.threads = threads;
  auto t1 = Clock::now();
  nbv::NbvSearch search(space, ss);
  auto t2 = Clock::now();
  nbv::OcclusionGrid grid = nbv::OcclusionGrid::from_map(scene.map, ss.occlusion.unknown_blocks);
  auto t3 = Clock::now();
  std::printf("viewpoint space: %u spheres x %d x %d positions x %d x %d orientations = %llu viewpoints\n",
              static_cast<unsigned>(space.sphere_count()), space.n_theta(), space.n_phi(), space.n_theta_o(),
              space.n_phi_o(), static_cast<unsigned long long>(space.size()));
  std::printf("setup: scene %.0f ms, orientation lookup %.1f ms, occlusion grid from map %.1f ms (%zu blocking voxels)\n",
              ms(t0, t1), ms(t1, t2), ms(t2, t3), grid.blocking_voxels());

  bool ok = true;
  std::vector<std::uint32_t> counts;
  std::printf("\n%8s %10s %10s %10s %12s %12s %12s %12s %10s %10s %9s %8s %8s %8s\n", "targets", "search_ms",
              "caps_ms", "count_ms", "cap_pos", "rays", "occluded", "increments", "subset", "bf_ms", "bf_full_s",
              "ratio", "differ", "grazing");
  for (int n : target_counts) {
    const auto targets = make_targets(scene, n, 1000U + static_cast<std::uint32_t>(n));
    nbv::SearchStats best;
    std::vector<double> times, cpu_times;
    for (int r = 0; r < reps + 1; ++r) {
      const double c0 = cpu_ms();
      auto st = search.run(targets, no_occlusion ? nullptr : &grid, counts);
      const double c1 = cpu_ms();
      if (r > 0 || reps == 1) cpu_times.push_back(c1 - c0);
      if (!st) {
        std::printf("search failed: %s\n", st.error().message.c_str());
        return 1;
      }
      if (r > 0 || reps == 1) times.push_back(st->total_ms);
      best = *st;
    }
    std::sort(times.begin(), times.end());
    const double median = times[times.size() / 2];
    std::sort(cpu_times.begin(), cpu_times.end());
    const double cpu_median = cpu_times[cpu_times.size() / 2];

    // brute force on a random subset of viewpoints, rays cast by the map owner's exact DDA
    const std::size_t subset_n = short_run ? 4000 : (n <= 200 ? 60000 : 30000);
    std::mt19937 rng(7U + static_cast<std::uint32_t>(n));
    std::vector<std::uint32_t> subset(subset_n);
    for (auto& v : subset) v = static_cast<std::uint32_t>(rng() % space.size());
    auto segment_blocked = [&](const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
      const auto st = scene.map.segment(a, b);
      return st == map::VolumeStatus::kOccupied || (ss.occlusion.unknown_blocks && st == map::VolumeStatus::kUnknown);
    };
    auto b0 = Clock::now();
    const auto bf = search.brute_force(targets, subset, segment_blocked);
    auto b1 = Clock::now();
    const double bf_ms = ms(b0, b1);
    const double bf_full_s = bf_ms / 1000.0 * static_cast<double>(space.size()) / static_cast<double>(subset_n);

    // differences; each explained when the disagreeing ray grazes a voxel boundary (a 1e-6 m
    // shift of its ends changes the map's answer)
    std::size_t differ = 0, grazing = 0, nonzero = 0;
    const std::uint32_t no = space.orientation_count();
    for (std::size_t i = 0; i < subset_n; ++i) {
      nonzero += bf[i] > 0;
      const std::uint32_t fast = counts[subset[i]];
      if (fast == bf[i]) continue;
      ++differ;
      const Eigen::Vector3d p = space.position(subset[i] / no);
      bool explained = true;
      for (const auto& t : targets) {
        const std::uint32_t vp = subset[i];
        const auto one = search.brute_force(std::span(&t, 1), std::span(&vp, 1), segment_blocked);
        const auto none = search.brute_force(std::span(&t, 1), std::span(&vp, 1), {});
        if (none[0] == 0 || one[0] == 1) continue;  // not seen geometrically, or seen by both walks
        const double dist = (p - t.position_m).norm();
        const Eigen::Vector3d a = t.position_m + (p - t.position_m) * (ss.occlusion.target_clearance_m / dist);
        if (grid.blocked(a, p) == segment_blocked(p, a)) continue;
        bool flips = false;
        for (int k = 0; k < 6 && !flips; ++k) {
          Eigen::Vector3d e = Eigen::Vector3d::Zero();
          e[k / 2] = (k % 2 ? -1e-6 : 1e-6);
          flips = segment_blocked(p + e, a + e) != segment_blocked(p, a);
        }
        if (!flips) explained = false;
      }
      grazing += explained;
    }
    const double ratio = bf_full_s * 1000.0 / median;
    std::printf("%8d %10.1f %10.2f %10.1f %12llu %12llu %12llu %12llu %10zu %10.0f %9.2f %8.0fx %8zu %8zu\n", n, median,
                best.caps_ms, best.count_ms, static_cast<unsigned long long>(best.cap_positions),
                static_cast<unsigned long long>(best.occlusion_rays), static_cast<unsigned long long>(best.occluded),
                static_cast<unsigned long long>(best.increments), subset_n, bf_ms, bf_full_s, ratio, differ, grazing);
    std::printf("         search wall: median of %zu runs %.1f ms (min %.1f, max %.1f); CPU time (all threads) median %.1f ms\n",
                times.size(), median, times.front(), times.back(), cpu_median);
    std::printf("         subset: %zu viewpoints see >= 1 target; brute force %.2f us per viewpoint\n", nonzero,
                bf_ms * 1000.0 / static_cast<double>(subset_n));
    if (differ != grazing) ok = false;
    if (nonzero < subset_n / 100) ok = false;  // the subset must exercise the counts
  }
  std::printf("\n%s\n", ok ? "agreement: all differences are grazing rays" : "AGREEMENT FAILED");
  return ok ? 0 : 1;
}
