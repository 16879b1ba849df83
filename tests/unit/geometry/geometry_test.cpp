#include <gtest/gtest.h>

#include <numbers>
#include <random>

#include "vantage/geometry/geometry.hpp"

namespace vg = vantage::geometry;

TEST(Geometry, RpyRoundTripOverRandomAngles) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> angle(-3.0, 3.0), pitch(-1.5, 1.5);
  for (int i = 0; i < 1000; ++i) {
    const Eigen::Vector3d rpy_in(angle(rng), pitch(rng), angle(rng));
    const vg::Pose pose = vg::from_xyz_rpy({1, 2, 3}, rpy_in);
    const vg::Pose back = vg::from_xyz_rpy({1, 2, 3}, vg::rpy(pose.linear()));
    EXPECT_LT(vg::rotation_angle(pose, back), 1e-9);
  }
}

TEST(Geometry, LookAlongPutsZOnTheAxisAndKeepsRigidity) {
  for (const Eigen::Vector3d& axis : {Eigen::Vector3d(1, 0, 0), Eigen::Vector3d(0, 0, -1),
                                     Eigen::Vector3d(0, 0, 1), Eigen::Vector3d(0.3, -0.4, 0.2)}) {
    for (double roll : {0.0, 1.0, -2.5}) {
      const vg::Pose pose = vg::look_along({0.1, 0.2, 0.3}, axis, roll);
      EXPECT_TRUE(vg::is_rigid(pose, 1e-12));
      EXPECT_LT((pose.linear().col(2) - axis.normalized()).norm(), 1e-12);
      EXPECT_LT((pose.translation() - Eigen::Vector3d(0.1, 0.2, 0.3)).norm(), 1e-15);
    }
  }
}

TEST(Geometry, NonFiniteAndNonRigidPosesAreDetected) {
  vg::Pose pose = vg::Pose::Identity();
  EXPECT_TRUE(vg::is_rigid(pose));
  pose.translation().x() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(vg::is_finite(pose));
  pose = vg::Pose::Identity();
  pose.linear()(0, 0) = 2.0;
  EXPECT_FALSE(vg::is_rigid(pose));
}

TEST(Geometry, MeshAppendTransformAndArea) {
  vg::TriangleMesh a;
  a.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  a.triangles = {{0, 1, 2}};
  vg::TriangleMesh b = a.transformed(vg::from_xyz_rpy({0, 0, 1}, {0, 0, 0}));
  a.append(b);
  ASSERT_EQ(a.size(), 2u);
  EXPECT_EQ(a.triangles[1], Eigen::Vector3i(3, 4, 5));
  EXPECT_NEAR(a.area(), 1.0, 1e-12);
  EXPECT_NEAR(a.bounds().max().z(), 1.0f, 1e-6f);
}
