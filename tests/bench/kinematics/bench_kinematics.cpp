// Per-call cost of forward kinematics (against urdfdom's own chain composition as the reference),
// closed-form IK (against a damped least-squares numerical IK from a nearby seed, the usual
// alternative), the sphere model and FCL self-collision. Plain main, prints a table with ratios.
// Usage: bench_kinematics [--short]
#include <urdf_parser/urdf_parser.h>

#include <chrono>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <random>
#include <sstream>

#include "vantage/kinematics/collision_model.hpp"

using namespace vantage;
using namespace vantage::kinematics;
using geometry::Pose;
using Clock = std::chrono::steady_clock;

namespace {

volatile double g_sink = 0.0;

template <typename F>
double ns_per_call(int n, F&& f) {
  const auto t0 = Clock::now();
  for (int i = 0; i < n; ++i) f(i);
  return std::chrono::duration<double, std::nano>(Clock::now() - t0).count() / n;
}

// Reference FK: urdfdom's Pose/Rotation arithmetic along the chain.
struct UrdfChain {
  std::vector<urdf::JointConstSharedPtr> joints;
  explicit UrdfChain(const urdf::ModelInterfaceSharedPtr& model) {
    auto link = model->getRoot();
    while (link && !link->child_joints.empty()) {
      joints.push_back(link->child_joints.front());
      link = model->getLink(link->child_joints.front()->child_link_name);
    }
  }
  urdf::Vector3 compose(const Joints& q) const {
    urdf::Vector3 p(0, 0, 0);
    urdf::Rotation R(0, 0, 0, 1);
    int k = 0;
    for (std::size_t i = 1; i < joints.size(); ++i) {
      const auto& j = *joints[i];
      p = p + R * j.parent_to_joint_origin_transform.position;
      R = R * j.parent_to_joint_origin_transform.rotation;
      const double a = q[k++];
      R = R * urdf::Rotation(j.axis.x * std::sin(a / 2), j.axis.y * std::sin(a / 2), j.axis.z * std::sin(a / 2), std::cos(a / 2));
    }
    return p;
  }
};

// Reference IK: damped least squares on the flange pose with a numerical Jacobian.
Joints dls_ik(const ArmModel& arm, const Pose& target, Joints q, int& iterations) {
  for (iterations = 0; iterations < 100; ++iterations) {
    const Pose T = arm.forward_flange(q);
    Eigen::Matrix<double, 6, 1> e;
    e.head<3>() = target.translation() - T.translation();
    const Eigen::AngleAxisd aa(target.linear() * T.linear().transpose());
    e.tail<3>() = aa.angle() * aa.axis();
    if (e.norm() < 1e-10) break;
    Eigen::Matrix<double, 6, 6> J;
    for (int i = 0; i < 6; ++i) {
      Joints dq = q;
      dq[i] += 1e-7;
      const Pose Td = arm.forward_flange(dq);
      J.block<3, 1>(0, i) = (Td.translation() - T.translation()) / 1e-7;
      const Eigen::AngleAxisd da(Td.linear() * T.linear().transpose());
      J.block<3, 1>(3, i) = da.angle() * da.axis() / 1e-7;
    }
    const double lambda2 = 1e-6;
    q += J.transpose() * (J * J.transpose() + lambda2 * Eigen::Matrix<double, 6, 6>::Identity()).ldlt().solve(e);
  }
  return q;
}

}  // namespace

int main(int argc, char** argv) {
  const bool is_short = argc > 1 && std::strcmp(argv[1], "--short") == 0;
  const int n = is_short ? 2000 : 200000;
  const int n_slow = is_short ? 200 : 20000;
  std::printf("%-22s %-34s %12s %12s %8s\n", "arm", "operation", "ns/call", "reference", "ratio");
  for (const char* name : {"kuka_kr5_sixx_r650", "large_6r"}) {
    const ArmModel arm = ArmModel::builtin(name, Pose::Identity());
    const RobotCollisionModel robot(arm);
    std::mt19937_64 rng(1);
    std::vector<Joints> qs(1024);
    for (auto& q : qs) {
      for (int i = 0; i < 6; ++i) {
        q[i] = std::uniform_real_distribution<double>(arm.limits().lower_rad[i], arm.limits().upper_rad[i])(rng);
      }
    }
    std::vector<Pose> poses(qs.size());
    for (std::size_t i = 0; i < qs.size(); ++i) poses[i] = arm.forward(qs[i]);
    auto q_at = [&](int i) -> const Joints& { return qs[static_cast<std::size_t>(i) & 1023]; };

    const double fk = ns_per_call(n, [&](int i) { g_sink = g_sink + arm.forward(q_at(i)).translation().x(); });
    double fk_ref = 0.0;
    if (std::strcmp(name, "kuka_kr5_sixx_r650") == 0) {
      std::ifstream in(std::string(VANTAGE_SOURCE_DIR) + "/config/robots/kuka_kr5_sixx_r650/kr5_sixx_r650.urdf");
      std::stringstream ss;
      ss << in.rdbuf();
      const UrdfChain chain(urdf::parseURDF(ss.str()));
      fk_ref = ns_per_call(n, [&](int i) { g_sink = g_sink + chain.compose(q_at(i)).x; });
    }
    std::printf("%-22s %-34s %12.1f %12s %8s\n", name, "forward (T_world_sensor)", fk,
                fk_ref > 0 ? std::to_string(fk_ref).substr(0, 7).c_str() : "-",
                fk_ref > 0 ? std::to_string(fk_ref / fk).substr(0, 5).c_str() : "-");
    ArmModel::FramePoses frames;
    const double lp = ns_per_call(n, [&](int i) {
      arm.link_poses(q_at(i), frames);
      g_sink = g_sink + frames[7].translation().x();
    });
    std::printf("%-22s %-34s %12.1f %12s %8s\n", name, "link_poses (8 frames)", lp, "-", "-");

    std::size_t total = 0;
    const double ik = ns_per_call(n, [&](int i) { total += arm.inverse(poses[static_cast<std::size_t>(i) & 1023]).size(); });
    int iters_total = 0, converged = 0;
    const double dls = ns_per_call(n_slow, [&](int i) {
      const auto k = static_cast<std::size_t>(i) & 1023;
      Joints seed = qs[k];
      seed.array() += 0.05;  // a nearby seed: numerical IK gives one solution, if it converges
      int it = 0;
      const Joints q = dls_ik(arm, arm.forward_flange(qs[k]), seed, it);
      iters_total += it;
      if ((arm.forward_flange(q).translation() - arm.forward_flange(qs[k]).translation()).norm() < 1e-9) ++converged;
    });
    std::printf("%-22s %-34s %12.1f %12.1f %8.1f   (%.2f solutions/pose; DLS: 1 solution, %.1f iterations, %d/%d converged)\n",
                name, "inverse (all branches)", ik, dls, dls / ik, static_cast<double>(total) / n,
                static_cast<double>(iters_total) / n_slow, converged, n_slow);

    std::vector<Sphere> spheres;
    const double sp = ns_per_call(n, [&](int i) {
      robot.spheres(q_at(i), spheres);
      g_sink = g_sink + spheres[0].radius_m;
    });
    int collisions = 0;
    const double sc = ns_per_call(n_slow, [&](int i) { collisions += robot.self_collision(q_at(i)) ? 1 : 0; });
    const double md = ns_per_call(n, [&](int i) { g_sink = g_sink + robot.max_displacement_m(q_at(i), q_at(i + 1)); });
    std::printf("%-22s %-34s %12.1f %12s %8s   (%zu spheres)\n", name, "spheres (world frame)", sp, "-", "-", spheres.size());
    std::printf("%-22s %-34s %12.1f %12.1f %8.1f   (reference = spheres; %d/%d configurations collide)\n", name,
                "self_collision (FCL meshes)", sc, sp, sc / sp, collisions, n_slow);
    std::printf("%-22s %-34s %12.1f %12s %8s\n", name, "max_displacement_m", md, "-", "-");
  }
  return g_sink == 12345.678 ? 1 : 0;
}
