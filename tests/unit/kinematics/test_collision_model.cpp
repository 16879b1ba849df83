// RobotCollisionModel: the sphere cover is conservative, self-collision is sane, and the
// displacement bound is a true bound.
#include <gtest/gtest.h>

#include "test_util.hpp"
#include "vantage/kinematics/collision_model.hpp"

namespace vantage::kinematics {
namespace {

using geometry::Pose;

class CollisionBothArms : public ::testing::TestWithParam<std::string> {};

// Random points on the triangles of frame f, in world coordinates.
std::vector<Eigen::Vector3d> surface_points(const ArmModel& arm, const std::vector<Pose>& T, int f, int n,
                                            std::mt19937_64& rng) {
  const auto& m = arm.shape(f).mesh;
  std::vector<Eigen::Vector3d> out;
  if (m.empty()) return out;
  std::uniform_int_distribution<std::size_t> tri(0, m.triangles.size() - 1);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  for (int i = 0; i < n; ++i) {
    const auto& t = m.triangles[tri(rng)];
    double u = U(rng), v = U(rng);
    if (u + v > 1.0) {
      u = 1.0 - u;
      v = 1.0 - v;
    }
    const Eigen::Vector3d a = m.vertices[static_cast<std::size_t>(t[0])].cast<double>();
    const Eigen::Vector3d b = m.vertices[static_cast<std::size_t>(t[1])].cast<double>();
    const Eigen::Vector3d c = m.vertices[static_cast<std::size_t>(t[2])].cast<double>();
    out.push_back(T[static_cast<std::size_t>(f)] * (a + u * (b - a) + v * (c - a)));
  }
  return out;
}

TEST_P(CollisionBothArms, SpheresCoverEveryLinkWithPadding) {
  const ArmModel arm = ArmModel::builtin(GetParam(), test::test_base());
  SphereModelSettings settings;
  const RobotCollisionModel robot(arm, settings);
  ASSERT_FALSE(robot.link_spheres().empty());
  std::mt19937_64 rng(11);
  std::vector<Sphere> spheres;
  std::vector<Pose> T;
  double worst_margin = 1e9;
  for (int n = 0; n < 10; ++n) {
    const Joints q = test::random_joints(arm.limits(), rng);
    robot.spheres(q, spheres);
    arm.link_poses(q, T);
    ASSERT_EQ(spheres.size(), robot.link_spheres().size());
    for (int f = 1; f < ArmModel::kNumFrames; ++f) {
      for (const auto& p : surface_points(arm, T, f, 2000, rng)) {
        // Covered by a sphere of the same frame, with the padding to spare.
        double margin = -1e9;
        for (std::size_t s = 0; s < spheres.size(); ++s) {
          if (robot.link_spheres()[s].frame != f) continue;
          margin = std::max(margin, spheres[s].radius_m - settings.padding_m - (p - spheres[s].center_m).norm());
        }
        worst_margin = std::min(worst_margin, margin);
      }
    }
  }
  EXPECT_GE(worst_margin, 0.0);
  double max_r = 0.0;
  for (const auto& s : robot.link_spheres()) max_r = std::max(max_r, s.radius_m);
  std::printf("[%s] %zu spheres (max radius %.3f m); worst cover margin beyond padding %.4f m\n", GetParam().c_str(),
              robot.link_spheres().size(), max_r, worst_margin);
}

TEST_P(CollisionBothArms, HomeIsFreeAndAFoldedArmCollides) {
  const ArmModel arm = ArmModel::builtin(GetParam(), test::test_base());
  const RobotCollisionModel robot(arm);
  EXPECT_FALSE(robot.self_collision(arm.home()));
  std::printf("[%s] checked pairs:", GetParam().c_str());
  for (const auto& p : robot.checked_pairs()) std::printf(" %d-%d", p.a, p.b);
  std::printf("; allowed:");
  for (const auto& p : robot.allowed_pairs()) std::printf(" %d-%d", p.a, p.b);
  std::printf("\n");
  // Folded: the KR5 bent forward and down onto its own base; the large arm's forearm folded back
  // onto its upper arm.
  Joints folded = Joints::Zero();
  if (GetParam() == "large_6r") {
    folded[2] = -2.5;
  } else {
    folded[1] = 2.0;
    folded[2] = 0.9;
  }
  ASSERT_TRUE(arm.within_limits(folded));
  const auto pairs = robot.self_collision_pairs(folded);
  EXPECT_TRUE(robot.self_collision(folded));
  EXPECT_FALSE(pairs.empty());
  std::printf("[%s] folded: colliding", GetParam().c_str());
  for (const auto& p : pairs) {
    std::printf(" %s-%s", arm.frame_names()[static_cast<std::size_t>(p.a)].c_str(),
                arm.frame_names()[static_cast<std::size_t>(p.b)].c_str());
  }
  std::printf("\n");
  // Wrist/sensor contacts stay checked: the sensor body does not touch the wrist at home.
  bool wrist_sensor_checked = false;
  for (const auto& p : robot.checked_pairs()) wrist_sensor_checked = wrist_sensor_checked || (p.a == 5 && p.b == 7);
  EXPECT_TRUE(wrist_sensor_checked);
}

TEST_P(CollisionBothArms, SelfCollisionTablesChangeNoAnswer) {
  const ArmModel arm = ArmModel::builtin(GetParam(), test::test_base());
  SphereModelSettings plain;
  plain.self_collision_tables = false;
  const RobotCollisionModel fast(arm), exact(arm, plain);
  std::mt19937_64 rng(31);
  int collide = 0, disagree = 0;
  constexpr int kN = 3000;
  for (int n = 0; n < kN; ++n) {
    Joints q = test::random_joints(arm.limits(), rng);
    if (n % 3 == 0) q[4] = std::uniform_real_distribution<double>(-2.2, 2.2)(rng);  // wrist near its folds
    const bool a = fast.self_collision(q), b = exact.self_collision(q);
    collide += b ? 1 : 0;
    disagree += a != b ? 1 : 0;
  }
  EXPECT_EQ(disagree, 0);
  std::printf("[%s] %d/%d configurations in self-collision; tables and exact checks agree on all\n", GetParam().c_str(),
              collide, kN);
}

TEST_P(CollisionBothArms, MaxDisplacementBoundsTheTravelOfEveryPoint) {
  const ArmModel arm = ArmModel::builtin(GetParam(), test::test_base());
  const RobotCollisionModel robot(arm);
  std::mt19937_64 rng(21);
  double worst_ratio = 0.0;
  for (int n = 0; n < 200; ++n) {
    const Joints qa = test::random_joints(arm.limits(), rng);
    // Short and long segments.
    Joints qb = qa + (test::random_joints(arm.limits(), rng) - qa) * (n % 2 ? 1.0 : 0.02);
    const double bound = robot.max_displacement_m(qa, qb);
    EXPECT_NEAR(bound, robot.max_displacement_m(qb, qa), 1e-12);
    // Travel of the mesh vertices along the segment, measured as path length over fine steps.
    std::vector<std::vector<Pose>> steps(21);
    for (int s = 0; s <= 20; ++s) arm.link_poses(qa + (qb - qa) * (s / 20.0), steps[static_cast<std::size_t>(s)]);
    double worst = 0.0;
    for (int f = 1; f < ArmModel::kNumFrames; ++f) {
      const auto& m = arm.shape(f).mesh;
      const auto fi = static_cast<std::size_t>(f);
      for (std::size_t v = 0; v < m.vertices.size(); v += 5) {
        double path = 0.0;
        const Eigen::Vector3d x = m.vertices[v].cast<double>();
        for (std::size_t s = 1; s <= 20; ++s) path += (steps[s][fi] * x - steps[s - 1][fi] * x).norm();
        worst = std::max(worst, path);
      }
    }
    EXPECT_LE(worst, bound + 1e-12);
    worst_ratio = std::max(worst_ratio, worst / bound);
  }
  std::printf("[%s] lever arms R_i: %s m; worst measured travel / bound = %.3f\n", GetParam().c_str(),
              [&] {
                std::string s;
                for (int i = 0; i < 6; ++i) s += std::to_string(robot.lever_arms_m()[i]).substr(0, 5) + " ";
                return s;
              }().c_str(),
              worst_ratio);
}

INSTANTIATE_TEST_SUITE_P(Arms, CollisionBothArms, ::testing::Values("kuka_kr5_sixx_r650", "large_6r"));

}  // namespace
}  // namespace vantage::kinematics
