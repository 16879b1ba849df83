#pragma once
// How a motion plan request ended: one vocabulary for the motion planner (which returns it), the
// coordinator's port (which acts on it) and, converted once at each node, the PlanResult message's
// PlanStatus (idl/motion.idl). Each value says one thing: a goal in unknown space is not one in
// collision (the first waits for a scan, the second never clears).

#include <cstdint>
#include <string_view>

namespace vantage {

enum class PlanStatus : std::uint8_t {
  kOk = 0,
  kNoIk = 1,                ///< no inverse kinematics solution within the joint limits
  kGoalsInCollision = 2,    ///< every IK goal collides (map obstacle or self-collision)
  kGoalsUnknown = 3,        ///< no goal is known free; some touch unknown space
  kUnreachable = 4,         ///< free goals exist but no path in the known free space
  kTimeout = 5,
  kStartInvalid = 6,        ///< the current configuration is not in known free space / out of limits
  kInvalidRequest = 7,      ///< malformed request (non-finite pose, empty list, ...)
  kNothingToExplore = 8,    ///< no reachable configuration would see anything unknown
  kVersionUnavailable = 9,  ///< the motion service does not hold the request's map version (its node says so)
  kFailed = 10,             ///< anything else: a path longer than a message holds, a status not known here
};
std::string_view to_string(PlanStatus status);

}  // namespace vantage
