// ArmModel: URDF loading, the derived ortho-parallel parameters, FK against urdfdom's own chain.
#include <gtest/gtest.h>
#include <urdf_parser/urdf_parser.h>

#include <fstream>
#include <sstream>

#include "test_util.hpp"

namespace vantage::kinematics {
namespace {

using geometry::Pose;

// Composes the chain with urdfdom's own Pose/Rotation arithmetic (no Eigen, no ArmModel code).
struct UrdfChain {
  urdf::ModelInterfaceSharedPtr model;
  std::vector<urdf::JointConstSharedPtr> joints;  // root to tip, fixed included

  explicit UrdfChain(const std::string& xml) : model(urdf::parseURDF(xml)) {
    auto link = model->getRoot();
    while (link && !link->child_joints.empty()) {
      joints.push_back(link->child_joints.front());
      link = model->getLink(link->child_joints.front()->child_link_name);
    }
  }
  // T_root_tip, starting after `skip` leading joints.
  Pose compose(const Joints& q, std::size_t skip) const {
    urdf::Vector3 p(0, 0, 0);
    urdf::Rotation R(0, 0, 0, 1);
    int k = 0;
    for (std::size_t i = skip; i < joints.size(); ++i) {
      const auto& j = *joints[i];
      const auto& o = j.parent_to_joint_origin_transform;
      p = p + R * o.position;
      R = R * o.rotation;
      if (j.type == urdf::Joint::REVOLUTE) {
        const double a = q[k++];
        urdf::Vector3 ax = j.axis;
        const double n = std::sqrt(ax.x * ax.x + ax.y * ax.y + ax.z * ax.z);
        urdf::Rotation r(ax.x / n * std::sin(a / 2), ax.y / n * std::sin(a / 2), ax.z / n * std::sin(a / 2), std::cos(a / 2));
        R = R * r;
      }
    }
    double x, y, z, w;
    R.getQuaternion(x, y, z, w);
    Pose T = Pose::Identity();
    T.linear() = Eigen::Quaterniond(w, x, y, z).toRotationMatrix();
    T.translation() = Eigen::Vector3d(p.x, p.y, p.z);
    return T;
  }
};

// A geometry-free 6R chain with the given axes for joints 2 and 3.
std::string simple_6r(const std::string& axis2, const std::string& axis3) {
  const char* axes[6] = {"0 0 1", axis2.c_str(), axis3.c_str(), "0 0 1", "0 1 0", "0 0 1"};
  const char* xyz[6] = {"0 0 0.3", "0.1 0 0.2", "0 0 0.5", "0 0 0.2", "0 0 0.3", "0 0 0.1"};
  std::string s = "<robot name='simple'><link name='l0'/>";
  for (int i = 0; i < 6; ++i) {
    s += "<link name='l" + std::to_string(i + 1) + "'/><joint name='j" + std::to_string(i + 1) +
         "' type='revolute'><parent link='l" + std::to_string(i) + "'/><child link='l" + std::to_string(i + 1) +
         "'/><origin xyz='" + xyz[i] + "'/><axis xyz='" + axes[i] +
         "'/><limit lower='-3' upper='3' effort='0' velocity='1'/></joint>";
  }
  return s + "</robot>";
}

std::string read(const std::filesystem::path& f) {
  std::ifstream in(f);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

TEST(ArmModel, LoadsKr5WithLimitsAndDerivedParameters) {
  const ArmModel arm = ArmModel::from_urdf(test::kr5_urdf(), Pose::Identity());
  EXPECT_EQ(arm.joint_names()[0], "shoulder_yaw");
  EXPECT_EQ(arm.joint_names()[5], "wrist_roll");
  EXPECT_EQ(arm.frame_names()[0], "base_link");
  EXPECT_EQ(arm.frame_names()[6], "palm");
  EXPECT_DOUBLE_EQ(arm.limits().lower_rad[1], -1.745329252);
  EXPECT_DOUBLE_EQ(arm.limits().upper_rad[2], 0.959931089);
  EXPECT_DOUBLE_EQ(arm.limits().max_velocity_rad_s[5], 11.5191731);
  const auto& p = arm.params();
  // Hand-checked from the URDF: axis 2 at 0.203 + 0.13 above the base, 0.075 forward; upper arm 0.27;
  // the wrist centre 0.106 + 0.187 beyond axis 3 along the forearm, 0.09 above it; flange 0.052 beyond.
  EXPECT_NEAR(p.a1, 0.075, 1e-12);
  EXPECT_NEAR(p.c1, 0.203 + 0.13, 1e-12);  // KUKA's data sheet: 0.335
  EXPECT_NEAR(p.c2, 0.27, 1e-12);
  EXPECT_NEAR(std::abs(p.a2), 0.09, 1e-12);
  EXPECT_NEAR(p.c3, 0.10599996023205 + 0.187, 1e-12);
  EXPECT_NEAR(p.c4, 0.052, 1e-12);
  EXPECT_NEAR(p.b, 0.0735 - 0.0055 - 0.0680006418263501, 1e-12);
  EXPECT_LT(arm.derivation().max_position_error_m, 1e-12);
  EXPECT_LT(arm.derivation().max_rotation_error_rad, 1e-12);
  std::printf("KR5 params: a1 %.6f a2 %.6f b %.3g c1 %.6f c2 %.6f c3 %.6f c4 %.6f | offsets %.4f %.4f %.4f %.4f %.4f %.4f"
              " | signs %d %d %d %d %d %d | derivation error %.2e m %.2e rad\n",
              p.a1, p.a2, p.b, p.c1, p.c2, p.c3, p.c4, p.offset_rad[0], p.offset_rad[1], p.offset_rad[2], p.offset_rad[3],
              p.offset_rad[4], p.offset_rad[5], p.sign[0], p.sign[1], p.sign[2], p.sign[3], p.sign[4], p.sign[5],
              arm.derivation().max_position_error_m, arm.derivation().max_rotation_error_rad);
}

TEST(ArmModel, BuiltinLarge6rHasKr16Parameters) {
  const ArmModel arm = ArmModel::builtin("large_6r", Pose::Identity());
  const auto& p = arm.params();
  EXPECT_NEAR(p.a1, 0.26, 1e-12);
  EXPECT_NEAR(p.a2, -0.035, 1e-12);
  EXPECT_NEAR(p.b, 0.0, 1e-12);
  EXPECT_NEAR(p.c1, 0.675, 1e-12);
  EXPECT_NEAR(p.c2, 0.68, 1e-12);
  EXPECT_NEAR(p.c3, 0.67, 1e-12);
  EXPECT_NEAR(p.c4, 0.158, 1e-12);
  for (int i = 0; i < 6; ++i) {
    EXPECT_NEAR(p.offset_rad[i], 0.0, 1e-12);
    EXPECT_EQ(p.sign[static_cast<std::size_t>(i)], 1);
  }
  // Straight up: the flange sits at a1 + a2 forward, c1 + c2 + c3 + c4 high.
  const Pose T = arm.forward_flange(Joints::Zero());
  EXPECT_NEAR((T.translation() - Eigen::Vector3d(0.225, 0, 0.675 + 0.68 + 0.67 + 0.158)).norm(), 0.0, 1e-12);
  EXPECT_THROW(ArmModel::builtin("no_such_arm", Pose::Identity()), ConfigError);
}

TEST(ArmModel, ConfigParametersAreAcceptedAndWrongOnesRejected) {
  const ArmModel derived = ArmModel::builtin("large_6r", Pose::Identity());
  UrdfOptions opt;
  opt.params = derived.params();
  const std::string xml = read(test::kr5_urdf());
  const ArmModel kr5 = ArmModel::from_urdf(test::kr5_urdf(), Pose::Identity());
  opt.params = kr5.params();
  EXPECT_NO_THROW(ArmModel::from_urdf(test::kr5_urdf(), Pose::Identity(), std::nullopt, opt));
  opt.params->c2 += 0.01;
  EXPECT_THROW(ArmModel::from_urdf(test::kr5_urdf(), Pose::Identity(), std::nullopt, opt), ConfigError);
}

TEST(ArmModel, BadFilesNameTheProblem) {
  try {
    ArmModel::from_urdf("/nonexistent/arm.urdf", Pose::Identity());
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/arm.urdf"), std::string::npos);
  }
  EXPECT_THROW(ArmModel::from_urdf_string("<robot>", {}, Pose::Identity()), ConfigError);
  // A 6R arm whose axes 2 and 3 are not parallel is not ortho-parallel.
  try {
    ArmModel::from_urdf_string(simple_6r("0 1 0", "1 0 0"), {}, Pose::Identity(), std::nullopt, {}, "bent.urdf");
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("bent.urdf"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("axes 2 and 3"), std::string::npos);
  }
  EXPECT_NO_THROW(ArmModel::from_urdf_string(simple_6r("0 1 0", "0 -1 0"), {}, Pose::Identity()));
}

TEST(ArmModel, ForwardMatchesUrdfdomChainComposition) {
  const std::string xml = read(test::kr5_urdf());
  const UrdfChain chain(xml);
  ASSERT_EQ(chain.joints.size(), 7u);  // arm_to_world_fixed + 6
  const Pose T_wb = test::test_base();
  const ArmModel dropped = ArmModel::from_urdf(test::kr5_urdf(), T_wb);
  UrdfOptions keep;
  keep.drop_root_fixed_joints = false;
  const ArmModel kept = ArmModel::from_urdf(test::kr5_urdf(), Pose::Identity(), std::nullopt, keep);
  std::mt19937_64 rng(7);
  double err_drop = 0, err_keep = 0, err_rot = 0;
  for (int n = 0; n < 2000; ++n) {
    const Joints q = test::random_joints(dropped.limits(), rng);
    const Pose a = T_wb * chain.compose(q, 1);
    const Pose b = dropped.forward_flange(q);
    err_drop = std::max(err_drop, (a.translation() - b.translation()).norm());
    err_rot = std::max(err_rot, geometry::rotation_angle(a, b));
    const Pose c = chain.compose(q, 0);
    err_keep = std::max(err_keep, (c.translation() - kept.forward_flange(q).translation()).norm());
    err_rot = std::max(err_rot, geometry::rotation_angle(c, kept.forward_flange(q)));
    std::vector<Pose> poses;
    dropped.link_poses(q, poses);
    ASSERT_EQ(poses.size(), 8u);
    EXPECT_LT((poses[6].translation() - b.translation()).norm(), 1e-12);
    EXPECT_LT((poses[7].translation() - dropped.forward(q).translation()).norm(), 1e-12);
  }
  EXPECT_LT(err_drop, 1e-12);
  EXPECT_LT(err_keep, 1e-12);
  EXPECT_LT(err_rot, 1e-12);
}

TEST(ArmModel, DefaultMountLooksAlongTheApproachAxis) {
  for (const char* name : {"large_6r", "kuka_kr5_sixx_r650"}) {
    const ArmModel arm = ArmModel::builtin(name, test::test_base());
    std::mt19937_64 rng(3);
    const Joints q = test::random_joints(arm.limits(), rng);
    std::vector<Pose> T;
    arm.link_poses(q, T);
    const Pose T_flange = T[6], T_sensor = T[7];
    // The sensor lies 8 cm beyond the flange on its own viewing axis, which is axis 6 pointing away
    // from the wrist centre (frame 5's origin lies on axes 5 and 4 for both arms).
    const Eigen::Vector3d d = T_sensor.translation() - T_flange.translation();
    EXPECT_NEAR(d.norm(), 0.08, 1e-12) << name;
    EXPECT_NEAR(d.normalized().dot(T_sensor.linear().col(2)), 1.0, 1e-12) << name;
    const Eigen::Vector3d axis6 = T_flange.linear() * arm.joint_axis(5);
    EXPECT_NEAR(std::abs(axis6.dot(T_sensor.linear().col(2))), 1.0, 1e-12) << name;
    // The sensor frame is right-handed (x right, y down, z forward).
    EXPECT_NEAR(T_sensor.linear().determinant(), 1.0, 1e-12);
    const auto ik = arm.inverse(T_sensor, &q);
    ASSERT_TRUE(ik.ok());
  }
}

}  // namespace
}  // namespace vantage::kinematics
