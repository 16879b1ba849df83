#pragma once
// A triangle mesh as an FCL collision geometry. FCL's types appear here, so only sources that
// link FCL themselves include this header (the collision models of the planner and of the
// simulated arm); the other kinematics headers stay free of FCL.
#include <fcl/geometry/bvh/BVH_model.h>

#include <memory>

#include "vantage/geometry/geometry.hpp"

namespace vantage::kinematics {

using FclMesh = fcl::BVHModel<fcl::OBBRSSd>;

/// The mesh's triangles in an OBBRSS bounding-volume hierarchy, built.
std::shared_ptr<FclMesh> make_fcl_mesh(const geometry::TriangleMesh& mesh);

}  // namespace vantage::kinematics
