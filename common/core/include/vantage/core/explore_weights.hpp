#pragma once
// What an exploration scan should resolve: one vocabulary for the coordinator's port (which asks
// for it) and the motion planner (which weighs by it); at each node it crosses as the
// PlanRequest's mode (kPlanExplore / kPlanExploreForViews, idl/motion.idl), converted once by
// dds::to_msg / dds::explore_weights_of.

#include <cstdint>

namespace vantage {

enum class ExploreWeights : std::uint8_t {
  kViewsAndRoadmap = 0,  ///< the unknown space that holds back the views' goals and the roadmap's waiting samples and edges
  kViewsOnly = 1,        ///< the views' goals only (modelling has stalled short of them)
};

}  // namespace vantage
