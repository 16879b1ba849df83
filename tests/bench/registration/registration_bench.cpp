// Registration + fusion of 256x256 bunny scans, side by side with PCL's point-to-point ICP
// (pcl::IterativeClosestPoint) and PCL GICP on the same scans, the same model and the same
// seeds, in the same run. Prints times (wall and process CPU), ratios and pose errors.
//   registration_bench [--scans N] [--no-gicp] [--check]
// --check (the ctest "bench" short version): exit 1 unless every registered pose is within 2 mm
// and 0.25 deg of ground truth; never checks time.
#include <chrono>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <numbers>
#include <string>
#include <thread>

#include "bunny_fixture.hpp"
#include "vantage/registration/pcl_reference.hpp"

using namespace vantage;
using namespace vantage::registration;

namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

struct Clock {
  std::chrono::steady_clock::time_point wall = std::chrono::steady_clock::now();
  std::clock_t cpu = std::clock();
  double wall_s() const { return std::chrono::duration<double>(std::chrono::steady_clock::now() - wall).count(); }
  double cpu_s() const { return static_cast<double>(std::clock() - cpu) / CLOCKS_PER_SEC; }
};

}  // namespace

int main(int argc, char** argv) {
  int scans = 10;
  bool gicp = true, check = false;
  int threads = 2;
  double ref_corr = 0.01;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--scans") && i + 1 < argc) scans = std::max(2, std::atoi(argv[++i]));
    else if (!std::strcmp(argv[i], "--no-gicp")) gicp = false;
    else if (!std::strcmp(argv[i], "--check")) check = true;
    else if (!std::strcmp(argv[i], "--pcl-corr") && i + 1 < argc) ref_corr = std::atof(argv[++i]);
    else if (!std::strcmp(argv[i], "--threads") && i + 1 < argc) threads = std::max(1, std::atoi(argv[++i]));
  }
  testing::BunnyWorld world;
  RegistrarSettings s;
  s.model.roi = world.roi();
  s.icp.threads = threads;
  s.model.threads = threads;
  Registrar reg(s);
  testing::PoseErrorModel err;
  err.calibration = geometry::from_xyz_rpy({0.003, -0.002, 0.002}, {0.3 * kDeg, -0.2 * kDeg, 0.1 * kDeg});
  err.noise_translation_m = 0.001;
  err.noise_rotation_rad = 0.05 * kDeg;
  std::mt19937_64 rng(8);
  const auto poses = testing::ring_views(world.center(), scans, 0.45, 30 * kDeg, 0.0, 36 * kDeg);

  std::printf("256x256 scans of the bunny at 0.45 m, noise sigma 3.3 mm; reported pose: calibration offset + noise\n");
  std::printf("errors against ground truth in the model frame (scan 1 defines it at its true pose here)\n\n");
  std::printf("scan  pts_roi | ours: wall_ms cpu_ms (reg+fuse)  err_mm err_deg | PCL ICP p2p: wall_ms err_mm err_deg | "
              "PCL GICP: wall_ms err_mm err_deg | reported err_mm err_deg\n");
  double ours_wall = 0, ours_cpu = 0, icp_wall = 0, gicp_wall = 0;
  double ours_et = 0, icp_et = 0, gicp_et = 0, rep_et = 0;
  double ours_max_t = 0, ours_max_r = 0;
  int n = 0;
  bool ok = true;
  for (int i = 0; i < scans; ++i) {
    // The first scan at its true pose: the model frame is the world, so errors read directly.
    const testing::View view{poses[static_cast<std::size_t>(i)],
                             i == 0 ? poses[0] : testing::reported_pose(poses[static_cast<std::size_t>(i)], err, rng)};
    const ScanInput scan = world.scan_input(view, static_cast<std::uint64_t>(i + 1));
    std::vector<Eigen::Vector3f> roi_pts;
    for (const auto& p : scan.points_sensor)
      if (s.model.roi.contains(view.T_reported * p.cast<double>())) roi_pts.push_back(p);
    ReferenceResult icp, gi;
    ReferenceSettings ref;
    ref.max_correspondence_m = ref_corr;
    if (i > 0) {  // PCL on the same model state, before ours fuses this scan
      const auto model_points = reg.model().points();
      icp = pcl_align(ReferenceMethod::kPointToPoint, roi_pts, model_points, view.T_reported, ref);
      if (gicp) gi = pcl_align(ReferenceMethod::kGicp, roi_pts, model_points, view.T_reported, ref);
    }
    const Clock c;
    const ProcessOutcome out = reg.process(scan);
    const double wall = c.wall_s(), cpu = c.cpu_s();
    if (i == 0) {
      std::printf("%4d %8zu | model initialised: %.1f ms\n", i + 1, roi_pts.size(), 1e3 * wall);
      continue;
    }
    const auto e = [&](const geometry::Pose& T) {
      return std::pair{1e3 * geometry::translation_distance(T, view.T_true), geometry::rotation_angle(T, view.T_true) / kDeg};
    };
    const auto [ot, orr] = e(out.scan.T_world_sensor);
    const auto [it, ir] = e(icp.T_world_sensor);
    const auto [gt, gr] = e(gi.T_world_sensor);
    const auto [rt, rr] = e(view.T_reported);
    std::printf("%4d %8zu | %8.1f %7.1f %-10s reg %5.1f fuse %5.1f %6.2f %6.3f | %11.1f %6.2f %6.3f | %8.1f %6.2f %6.3f | %6.2f %6.3f\n",
                i + 1, roi_pts.size(), 1e3 * wall, 1e3 * cpu, std::string(to_string(out.scan.status)).c_str(), 1e3 * out.scan.register_s,
                1e3 * out.scan.fuse_s, ot, orr,
                1e3 * icp.seconds, it, ir, 1e3 * gi.seconds, gt, gr, rt, rr);
    ++n;
    ours_wall += wall;
    ours_cpu += cpu;
    icp_wall += icp.seconds;
    gicp_wall += gi.seconds;
    ours_et += ot;
    icp_et += it;
    gicp_et += gt;
    rep_et += rt;
    ours_max_t = std::max(ours_max_t, ot);
    ours_max_r = std::max(ours_max_r, orr);
    ok = ok && out.scan.status == ScanStatus::kRegistered && ot < 2.0 && orr < 0.25;
  }
  std::printf("\nmean over %d scans: ours %.1f ms wall (%.1f ms CPU, 2 threads) | PCL ICP p2p %.1f ms (ratio %.1fx)", n,
              1e3 * ours_wall / n, 1e3 * ours_cpu / n, 1e3 * icp_wall / n, icp_wall / ours_wall);
  if (gicp) std::printf(" | PCL GICP %.1f ms (ratio %.1fx)", 1e3 * gicp_wall / n, gicp_wall / ours_wall);
  std::printf("\nmean translation error: ours %.2f mm (max %.2f mm, %.3f deg) | PCL ICP %.2f mm | PCL GICP %.2f mm | reported %.2f mm\n",
              ours_et / n, ours_max_t, ours_max_r, icp_et / n, gicp ? gicp_et / n : 0.0, rep_et / n);
  std::printf("paper (Pentium 4): 115 s per registration/integration; target here: <= 100 ms per scan\n");
  if (check && !ok) {
    std::printf("CHECK FAILED: a registered pose is off by more than 2 mm / 0.25 deg\n");
    return 1;
  }
  return 0;
}
