// Closed-form IK: every solution reproduces the pose, the original configuration is found,
// generic poses give 8 solutions where limits allow, singular poses give valid solutions or a
// clear status and never NaN. Both arms.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <numbers>

#include "test_util.hpp"

namespace vantage::kinematics {
namespace {

using geometry::Pose;
constexpr double kPi = std::numbers::pi;

ArmModel make_arm(const std::string& name) { return ArmModel::builtin(name, test::test_base()); }

bool same_mod_2pi(const Joints& a, const Joints& b, double tol) {
  for (int i = 0; i < 6; ++i) {
    if (angle_distance(a[i], b[i]) > tol) return false;
  }
  return true;
}

struct IkCheck {
  double max_pos_err = 0.0, max_rot_err = 0.0;
  bool all_finite = true, all_within_limits = true;
};

void check_solutions(const ArmModel& arm, const Pose& T, const IkSolutions& s, IkCheck& c) {
  for (const auto& sol : s) {
    c.all_finite = c.all_finite && sol.q.allFinite();
    c.all_within_limits = c.all_within_limits && arm.within_limits(sol.q);
    const Pose F = arm.forward(sol.q);
    c.max_pos_err = std::max(c.max_pos_err, (F.translation() - T.translation()).norm());
    c.max_rot_err = std::max(c.max_rot_err, geometry::rotation_angle(F, T));
  }
}

// The branches a pose has, from the geometry alone: on each shoulder side (axis 1 turned towards
// the wrist centre, or away from it) the upper arm (c2) and the forearm (k) close the triangle to
// the wrist centre when its distance s from axis 2 lies strictly between |c2 - k| and c2 + k; each
// side that does gives 4 branches (2 elbows x 2 wrists).
int branches_of(const ArmModel& arm, const Pose& T_world_sensor) {
  const OrthoParallelParams& P = arm.params();
  const Pose T_world_flange = T_world_sensor * arm.mount().T_flange_sensor.inverse();
  const Pose T_B_E = P.T_base_B.inverse() * arm.T_world_base().inverse() * T_world_flange * P.T_E_flange.inverse();
  const Eigen::Vector3d C = T_B_E.translation() - P.c4 * T_B_E.linear().col(2);
  const double root = std::sqrt(std::max(0.0, C.x() * C.x() + C.y() * C.y() - P.b * P.b));
  const double k = std::hypot(P.a2, P.c3);
  int branches = 0;
  for (const double along : {root - P.a1, root + P.a1}) {
    const double s = std::hypot(along, C.z() - P.c1);
    if (s > std::abs(P.c2 - k) && s < P.c2 + k) branches += 4;
  }
  return branches;
}

// Whether each joint of `q` has a representative q_i + 2 pi n within the arm's limits.
bool within_limits_mod_2pi(const ArmModel& arm, const Joints& q) {
  const JointLimits& L = arm.limits();
  for (int i = 0; i < 6; ++i) {
    const double n = std::ceil((L.lower_rad[i] - 1e-9 - q[i]) / (2 * kPi));
    if (q[i] + n * 2 * kPi > L.upper_rad[i] + 1e-9) return false;
  }
  return true;
}

class IkBothArms : public ::testing::TestWithParam<std::string> {};

TEST_P(IkBothArms, TenThousandRandomConfigurations) {
  const ArmModel arm = make_arm(GetParam());
  std::mt19937_64 rng(12345);
  IkCheck c;
  std::array<int, 9> histogram{};
  int found = 0, not_found = 0, singular = 0;
  double worst_match = 0.0;
  constexpr int kN = 10000;
  for (int n = 0; n < kN; ++n) {
    const Joints q = test::random_joints(arm.limits(), rng);
    const Pose T = arm.forward(q);
    const IkSolutions s = arm.inverse(T);
    ASSERT_EQ(s.status, IkStatus::kOk) << "q = " << q.transpose();
    if (s.singular != kNoSingularity) ++singular;
    check_solutions(arm, T, s, c);
    ++histogram[s.size()];
    double best = 1e9;
    for (const auto& sol : s) {
      double d = 0.0;
      for (int i = 0; i < 6; ++i) d = std::max(d, angle_distance(sol.q[i], q[i]));
      best = std::min(best, d);
    }
    worst_match = std::max(worst_match, best);
    (best < 1e-7 ? found : not_found)++;
    // The solutions are pairwise distinct configurations.
    for (std::size_t a = 0; a < s.size(); ++a) {
      for (std::size_t b = a + 1; b < s.size(); ++b) {
        EXPECT_GT((s[a].q - s[b].q).cwiseAbs().maxCoeff(), 1e-9);
      }
    }
  }
  EXPECT_TRUE(c.all_finite);
  EXPECT_TRUE(c.all_within_limits);
  EXPECT_LE(c.max_pos_err, 1e-9);
  EXPECT_LE(c.max_rot_err, 1e-9);
  EXPECT_EQ(not_found, 0);
  std::printf("[%s] %d poses: max FK error %.2e m, %.2e rad; original q found in %d/%d (worst %.2e rad); "
              "singular %d\n  solutions per pose (joint limits):",
              GetParam().c_str(), kN, c.max_pos_err, c.max_rot_err, found, kN, worst_match, singular);
  for (int k = 0; k <= 8; ++k) std::printf(" %d:%d", k, histogram[static_cast<std::size_t>(k)]);
  std::printf("\n");
}

TEST_P(IkBothArms, GenericPosesGiveEightSolutionsWithoutLimits) {
  ArmModel arm = make_arm(GetParam());
  const JointLimits original = arm.limits();
  JointLimits wide = original;
  wide.lower_rad.setConstant(-kPi);
  wide.upper_rad.setConstant(kPi);
  arm.set_limits(wide);
  std::mt19937_64 rng(99);
  std::array<int, 9> histogram{};
  IkCheck c;
  int reachable_eight = 0, reachable_four = 0;
  constexpr int kN = 10000;
  for (int n = 0; n < kN; ++n) {
    const Joints q = test::random_joints(wide, rng);
    const Pose T = arm.forward(q);
    const IkSolutions s = arm.inverse(T);
    ASSERT_TRUE(s.ok());
    check_solutions(arm, T, s, c);
    ++histogram[s.size()];
    // Every branch that reaches the pose is returned (limits cover the whole circle): all 8, or the
    // 4 of one shoulder side when the wrist centre is beyond the other side's reach.
    if (s.singular == kNoSingularity) {
      const int expected = branches_of(arm, T);
      EXPECT_EQ(s.reachable_branches, expected) << "q = " << q.transpose();
      EXPECT_EQ(s.size(), static_cast<std::size_t>(expected)) << "q = " << q.transpose();
      if (expected == 8) ++reachable_eight;
      if (expected == 4) ++reachable_four;
    }
  }
  EXPECT_LE(c.max_pos_err, 1e-9);
  EXPECT_LE(c.max_rot_err, 1e-9);
  // Both cases occur among the random poses.
  EXPECT_GT(reachable_eight, kN / 4);
  EXPECT_GT(reachable_four, 0);
  std::printf("[%s] joints in [-pi, pi]: solutions per pose:", GetParam().c_str());
  for (int k = 0; k <= 8; ++k) std::printf(" %d:%d", k, histogram[static_cast<std::size_t>(k)]);
  std::printf(" (max FK error %.2e m, %.2e rad)\n", c.max_pos_err, c.max_rot_err);
}

// theta = sign * q + offset  =>  q = sign * (theta - offset)
Joints q_of_theta(const OrthoParallelParams& p, const Joints& theta) {
  Joints q;
  for (int i = 0; i < 6; ++i) q[i] = p.sign[static_cast<std::size_t>(i)] * (theta[i] - p.offset_rad[i]);
  return q;
}

// `match_tol`: at the elbow singularity the elbow angle is determined only to ~sqrt(eps) (the pose
// does not depend on it to first order), so the original comes back to 1e-6 rad there.
void expect_valid_or_status(const ArmModel& arm, const ArmModel& unlimited, const Joints& q, std::uint8_t expect_flag,
                            const char* what, double match_tol = 1e-7) {
  const Pose T = arm.forward(q);
  for (const Joints* seed : {static_cast<const Joints*>(nullptr), &q}) {
    const IkSolutions s = arm.inverse(T, seed);
    EXPECT_TRUE(s.singular & expect_flag) << what << " flags " << int(s.singular);
    IkCheck c;
    check_solutions(arm, T, s, c);
    EXPECT_TRUE(c.all_finite) << what;
    EXPECT_LE(c.max_pos_err, 1e-9) << what;
    EXPECT_LE(c.max_rot_err, 1e-9) << what;
    if (arm.within_limits(q)) {
      EXPECT_TRUE(s.ok()) << what << ": " << to_string(s.status);
      if (seed) {
        // With the seed, the free angle is the seed's: the original configuration comes back.
        bool found = false;
        for (const auto& sol : s) found = found || same_mod_2pi(sol.q, q, match_tol);
        EXPECT_TRUE(found) << what;
      }
    } else {
      // The pose is reached (it is q's), so its configurations are those of the arm without
      // limits: kOk exactly when one of them has every joint within the limits, else kOutOfLimits.
      const IkSolutions all = unlimited.inverse(T, seed);
      ASSERT_TRUE(all.ok()) << what;
      bool any_within = false;
      for (const auto& sol : all) any_within = any_within || within_limits_mod_2pi(arm, sol.q);
      EXPECT_EQ(s.status, any_within ? IkStatus::kOk : IkStatus::kOutOfLimits) << what;
    }
  }
}

TEST_P(IkBothArms, SingularPosesGiveValidSolutionsOrAStatus) {
  const ArmModel arm = make_arm(GetParam());
  ArmModel unlimited = make_arm(GetParam());
  JointLimits whole = unlimited.limits();
  whole.lower_rad.setConstant(-kPi);
  whole.upper_rad.setConstant(kPi);
  unlimited.set_limits(whole);
  const auto& p = arm.params();
  const double k = std::hypot(p.a2, p.c3), psi3 = std::atan2(p.a2, p.c3);
  std::mt19937_64 rng(5);
  int tested = 0;
  for (int n = 0; n < 200; ++n) {
    const Joints q0 = test::random_joints(arm.limits(), rng);
    Joints theta;
    for (int i = 0; i < 6; ++i) theta[i] = p.sign[static_cast<std::size_t>(i)] * q0[i] + p.offset_rad[i];
    // Wrist: theta5 = 0 (axes 4 and 6 aligned).
    Joints t = theta;
    t[4] = 0.0;
    expect_valid_or_status(arm, unlimited, q_of_theta(p, t), kWristSingular, "wrist");
    // Elbow: stretched (theta3 + psi3 = 0) and folded (= pi).
    t = theta;
    t[2] = -psi3;
    expect_valid_or_status(arm, unlimited, q_of_theta(p, t), kElbowSingular, "elbow stretched", 1e-6);
    // Shoulder: wrist centre on axis 1 (both arms have b ~ 0).
    t = theta;
    const double x = -(p.a1 + p.c2 * std::sin(t[1])) / k;
    if (std::abs(x) <= 1.0 && std::abs(p.b) < 1e-6) {
      t[2] = std::asin(x) - psi3 - t[1];
      // b is ~1e-7 on the KR5: the wrist centre is within 1e-6 m of axis 1, the flag needs < 1e-10.
      const Joints q = q_of_theta(p, t);
      const Pose T = arm.forward(q);
      const IkSolutions s = arm.inverse(T, &q);
      IkCheck c;
      check_solutions(arm, T, s, c);
      EXPECT_TRUE(c.all_finite);
      EXPECT_LE(c.max_pos_err, 1e-9);
      EXPECT_LE(c.max_rot_err, 1e-9);
      if (std::abs(p.b) == 0.0) {
        EXPECT_TRUE(s.singular & kShoulderSingular);
      }
      if (arm.within_limits(q)) {
        EXPECT_TRUE(s.ok());
      }
      ++tested;
    }
    // Everything at once.
    t[4] = 0.0;
    const Joints q = q_of_theta(p, t);
    const IkSolutions s = arm.inverse(arm.forward(q), &q);
    for (const auto& sol : s) EXPECT_TRUE(sol.q.allFinite());
  }
  EXPECT_GT(tested, 50);
}

TEST_P(IkBothArms, UnreachableAndInvalidPosesGiveAStatus) {
  const ArmModel arm = make_arm(GetParam());
  Pose far = Pose::Identity();
  far.translation() = Eigen::Vector3d(10.0, 0.0, 0.0);
  EXPECT_EQ(arm.inverse(far).status, IkStatus::kUnreachable);
  EXPECT_TRUE(arm.inverse(far).empty());
  Pose nan = Pose::Identity();
  nan.translation().x() = std::nan("");
  EXPECT_EQ(arm.inverse(nan).status, IkStatus::kInvalidPose);
  Pose sheared = Pose::Identity();
  sheared.linear()(0, 1) = 0.5;
  EXPECT_EQ(arm.inverse(sheared).status, IkStatus::kInvalidPose);
}

TEST_P(IkBothArms, SeedChoosesTheRepresentativeOnWideJoints) {
  const ArmModel arm = make_arm(GetParam());
  // Joint 6 spans more than 2 pi on both arms: q6 and q6 - 2 pi are both within limits.
  ASSERT_GT(arm.limits().upper_rad[5] - arm.limits().lower_rad[5], 2 * kPi);
  Joints q = arm.home();
  q[1] += 0.3;
  q[2] -= 0.4;
  q[4] += 0.5;
  q[5] = 2.0;
  const auto eq = arm.equivalent_configurations(q);
  ASSERT_EQ(eq.size(), 2u);
  EXPECT_NEAR(eq[1][5], 2.0 - 2 * kPi, 1e-12);
  const Pose T = arm.forward(q);
  const auto s_default = arm.inverse(T);
  const auto s_seeded = arm.inverse(T, &eq[1]);
  bool default_has = false, seeded_has = false;
  for (const auto& sol : s_default) default_has = default_has || (sol.q - q).norm() < 1e-7;
  for (const auto& sol : s_seeded) seeded_has = seeded_has || (sol.q - eq[1]).norm() < 1e-7;
  EXPECT_TRUE(default_has);  // nearest the middle of the range (0)
  EXPECT_TRUE(seeded_has);   // nearest the seed
}

INSTANTIATE_TEST_SUITE_P(Arms, IkBothArms, ::testing::Values("kuka_kr5_sixx_r650", "large_6r"));

}  // namespace
}  // namespace vantage::kinematics
