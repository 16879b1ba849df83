// The driver node over real DDS against the emulator over loopback TCP: a scan request becomes a
// sweep checked by the "motion service" (here the test answers the kPlanSweep request), turned by
// the "arm" (the test executes the trajectory and publishes measured joint states), streamed and
// assembled: the image carries the request's id, the device's own size (UST-10LX: 180x180) and
// reads the wall's distance; a repeated request gets the same image, not a second sweep.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <condition_variable>
#include <mutex>
#include <numbers>
#include <thread>

#include "scip_node.hpp"
#include "vantage/dds/convert.hpp"
#include "vantage/dds/domain.hpp"
#include "vantage/robot/robot.hpp"
#include "vantage/scene/scene.hpp"
#include "vantage/scip/emulator.hpp"

namespace vantage::scip::node {
namespace {

using namespace std::chrono_literals;
const std::filesystem::path kScenes = std::filesystem::path(VANTAGE_SOURCE_DIR) / "config/scenes";

double sys_now() { return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count(); }

// The "arm" of the test: at rest at q0 until a trajectory comes, then along it (linear in time),
// then at its end. Its pose at any instant is what the emulator's wall is seen from.
struct FakeArm {
  kinematics::Joints q0;
  std::mutex m;
  std::optional<msg::JointTrajectory> moving;
  double moving_since = 0.0;
  kinematics::Joints rest;
  kinematics::Joints q_at(double t_sys) {
    std::lock_guard lock(m);
    if (!moving) return rest;
    const auto& pts = moving->points();
    const double t = t_sys - moving_since;
    std::size_t k = 1;
    while (k + 1 < pts.size() && pts[k].time_from_start_s() < t) ++k;
    const double t0 = pts[k - 1].time_from_start_s(), t1 = pts[k].time_from_start_s();
    const double w = std::clamp((t - t0) / (t1 - t0), 0.0, 1.0);
    kinematics::Joints q;
    for (int i = 0; i < 6; ++i) q[i] = pts[k - 1].positions_rad()[i] + w * (pts[k].positions_rad()[i] - pts[k - 1].positions_rad()[i]);
    return q;
  }
};

// A wall at `d` ahead of the view (q0), seen from the fake arm's pose at each line's instant.
class Wall : public LineSource {
 public:
  Wall(FakeArm& arm, const kinematics::ArmModel& model, double d, Eigen::Vector3d u)
      : arm_(arm), model_(model), d_(d), u_(u), T_ref_(model.forward(arm.q0)) {
    offset_ = sys_now() - std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
  }
  void measure(double t_s, std::span<const double> angles, std::span<float> ranges) override {
    const Eigen::Matrix3d R = T_ref_.linear().transpose() * model_.forward(arm_.q_at(t_s + offset_)).linear();
    for (std::size_t i = 0; i < angles.size(); ++i) {
      const Eigen::Vector3d dir = R * (std::sin(angles[i]) * u_ + std::cos(angles[i]) * Eigen::Vector3d::UnitZ());
      ranges[i] = dir.z() > 1e-3 ? static_cast<float>(d_ / dir.z()) : std::numeric_limits<float>::infinity();
    }
  }

 private:
  FakeArm& arm_;
  const kinematics::ArmModel& model_;
  double d_;
  Eigen::Vector3d u_;
  geometry::Pose T_ref_;
  double offset_;
};

TEST(ScipNode, ScanRequestBecomesACheckedSweepAndOneImage) {
  const double wall_m = 0.7;
  const scene::Scene scene = scene::load_scene(kScenes / "bunny.yaml");
  const kinematics::ArmModel arm = robot::make_arm(scene.setup.robot, scene.setup.file);
  auto axis = sweep_axis(arm);
  ASSERT_TRUE(axis);
  ASSERT_EQ(axis->kind, SweepKind::kNodding);  // the scenes' mount: the line nods through the cone
  FakeArm fake;
  fake.q0 = fake.rest = robot::initial_joints(scene.setup.robot);
  const kinematics::Joints q0 = fake.q0;
  Wall wall(fake, arm, wall_m, axis->beam_u);
  std::atomic<bool> emu_stop{false};
  std::mutex m;
  std::condition_variable cv;
  std::string address;
  ServeOptions so;
  so.model = ust_10lx();
  std::thread emu([&] {
    (void)serve_tcp(so, wall, 0, emu_stop, [&](const ServerEndpoint& e) {
      std::lock_guard lock(m);
      address = e.address;
      cv.notify_all();
    });
  });
  {
    std::unique_lock lock(m);
    cv.wait_for(lock, 5s, [&] { return !address.empty(); });
  }
  ASSERT_FALSE(address.empty());

  Driver driver(*parse_address(address));
  const int domain = dds::test_domain_id();
  dds::Participant node_participant{dds::ParticipantOptions().with_name("sensor").with_domain(domain)};
  dds::Participant peer{dds::ParticipantOptions().with_name("peer").with_domain(domain)};
  auto requests = peer.writer(dds::topics::kScanRequest);
  auto joints = peer.writer(dds::topics::kJointState);
  auto plan_results = peer.writer(dds::topics::kPlanResult);
  auto motion_results = peer.writer(dds::topics::kMotionResult);
  auto images = peer.reader(dds::topics::kRangeImage);
  auto plan_requests = peer.reader(dds::topics::kPlanRequest);
  auto trajectories = peer.reader(dds::topics::kTrajectory);

  NodeSettings settings;
  settings.run_id = "r";
  settings.sweep.lines = 64;
  auto node = std::make_unique<ScipNode>(node_participant, driver, arm, scene.setup.sensor.spec, settings);
  std::atomic<bool> stop{false};
  std::thread spinner([&] {
    while (!stop) node->loop().spin_once(10ms);
  });

  // The motion service's answer (as plan_sweep gives it: to one side of the cone, then across),
  // and the arm executing every trajectory it gets, reporting each when done.
  const double half = (22.5 + 2.0) * std::numbers::pi / 180.0;
  int plans_asked = 0, trajectories_run = 0;
  bool reported = true;
  std::thread arm_thread([&] {
    while (!stop) {
      while (auto pr = plan_requests.take()) {
        ++plans_asked;
        EXPECT_EQ(pr->mode(), msg::kPlanSweep);
        msg::PlanResult res;
        res.header(dds::make_header("r", pr->header().scan_sequence(), "world"));
        res.request_id(pr->request_id());
        res.status(msg::kPlanOk);
        res.reason("sweep test");
        res.chosen_goal_index(-1);
        const double start6 = pr->start_rad()[5];
        std::vector<double> q6{start6, start6 - half};
        for (int k = 1; k <= 4; ++k) q6.push_back(start6 - half + 2 * half * k / 4);
        for (std::size_t k = 0; k < q6.size(); ++k) {
          msg::TrajectoryPoint p;
          auto q = pr->start_rad();
          q[5] = q6[k];
          p.positions_rad(q);
          p.time_from_start_s(0.3 * static_cast<double>(k));
          res.trajectory().push_back(p);
        }
        res.goal_T_world_sensor(dds::to_msg(arm.forward(q0)));
        EXPECT_TRUE(plan_results.write(res));
      }
      while (auto t = trajectories.take()) {
        std::lock_guard lock(fake.m);
        fake.moving = *t;
        fake.moving_since = sys_now();
        reported = false;
        ++trajectories_run;
      }
      // The joint state carries the time its joints are of: stamped later, a preempted thread
      // put the sweep's lines a few milliseconds off (1.09 mm against the wall once in CI).
      const auto at = std::chrono::system_clock::now();
      const double now = std::chrono::duration<double>(at.time_since_epoch()).count();
      const kinematics::Joints q = fake.q_at(now);
      {
        std::lock_guard lock(fake.m);
        if (fake.moving && !reported && now - fake.moving_since > fake.moving->points().back().time_from_start_s()) {
          msg::MotionResult r;
          r.header(dds::make_header("r", 0, "world"));
          r.request_id(fake.moving->request_id());
          r.outcome(msg::kMotionReached);
          EXPECT_TRUE(motion_results.write(r));
          reported = true;
          fake.rest = q;
          fake.moving.reset();
        }
      }
      const auto stamp_ns = std::chrono::duration_cast<std::chrono::nanoseconds>(at.time_since_epoch()).count();
      msg::Header h = dds::make_header("r", 0, "world", static_cast<std::uint64_t>(stamp_ns));
      EXPECT_TRUE(joints.write(dds::to_msg(h, q, kinematics::Joints::Zero())));
      std::this_thread::sleep_for(20ms);
    }
  });

  // Every topic matched both ways before the request: the node's sweep then reaches the fake
  // motion service and arm (it waits for the arm's next joint state itself).
  ASSERT_TRUE(requests.wait_for_matched(1, 5s));
  ASSERT_TRUE(joints.wait_for_matched(1, 5s));
  ASSERT_TRUE(node->wait_for_subscribers(1, 5s));
  ASSERT_TRUE(plan_results.wait_for_matched(1, 5s));
  ASSERT_TRUE(motion_results.wait_for_matched(1, 5s));
  msg::ScanRequest req;
  req.header(dds::make_header("r", 1, "world"));
  req.request_id(11);
  ASSERT_TRUE(requests.write(req));
  auto image = images.wait_take(30s);
  ASSERT_TRUE(image);
  EXPECT_EQ(image->request_id(), 11u);
  EXPECT_EQ(image->header().scan_sequence(), 1u);
  EXPECT_EQ(image->width(), 180u);  // the UST-10LX's 0.25 degree steps over the 45 degree cone
  EXPECT_EQ(image->height(), 64u);  // one row per line
  EXPECT_EQ(trajectories_run, 3);   // to the sweep's start, across the cone, back to the view
  auto img = dds::to_range_image(*image);
  ASSERT_TRUE(img) << img.error().describe();
  // Posed at the view the sweep is centred on.
  EXPECT_NEAR(img->joints_rad[5], q0[5], 0.01);
  sensor_model::RayTable rays(img->spec);
  int valid = 0;
  double worst = 0;
  for (const auto& p : sensor_model::to_points(*img, rays, true)) {
    worst = std::max(worst, std::abs(p.point.z() - wall_m));
    ++valid;
  }
  EXPECT_GT(valid, static_cast<int>(0.95 * rays.cone_pixels().size()));
  EXPECT_LE(worst, 1e-3);
  // Asked again (the coordinator's wait ran out): the same image, no second sweep.
  req.request_id(12);
  ASSERT_TRUE(requests.write(req));
  auto again = images.wait_take(10s);
  ASSERT_TRUE(again);
  EXPECT_EQ(again->request_id(), 12u);
  EXPECT_EQ(again->ranges_m().size(), image->ranges_m().size());
  EXPECT_EQ(plans_asked, 1);
  EXPECT_EQ(node->scans_published(), 1u);
  // Back at the view it was asked to scan from (the coordinator plans on from there).
  EXPECT_NEAR(fake.q_at(sys_now())[5], q0[5], 1e-9);

  stop = true;
  arm_thread.join();
  spinner.join();
  node.reset();
  emu_stop = true;
  emu.join();
}

}  // namespace
}  // namespace vantage::scip::node
