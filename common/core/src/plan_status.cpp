#include "vantage/core/plan_status.hpp"

namespace vantage {

std::string_view to_string(PlanStatus status) {
  switch (status) {
    case PlanStatus::kOk: return "ok";
    case PlanStatus::kNoIk: return "no inverse kinematics solution";
    case PlanStatus::kGoalsInCollision: return "all goals in collision";
    case PlanStatus::kGoalsUnknown: return "all goals in unknown space";
    case PlanStatus::kUnreachable: return "unreachable in the known free space";
    case PlanStatus::kTimeout: return "timeout";
    case PlanStatus::kStartInvalid: return "start configuration invalid";
    case PlanStatus::kInvalidRequest: return "invalid request";
    case PlanStatus::kNothingToExplore: return "nothing to explore";
    case PlanStatus::kVersionUnavailable: return "map version unavailable";
    case PlanStatus::kFailed: return "failed";
  }
  return "unknown";
}

}  // namespace vantage
