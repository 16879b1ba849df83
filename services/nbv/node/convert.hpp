#pragma once
// The only place where the nbv core's types meet the IDL types.

#include <vantage/msg/nbv.h>

#include <string_view>
#include <vector>

#include "vantage/core/error.hpp"
#include "vantage/nbv/planner.hpp"

namespace vantage::nbv_node {

/// Request targets (optional in a request) as search targets; rejects non-finite values and
/// normals that are not unit length (the message says "unit").
Expected<std::vector<nbv::SearchTarget>> to_targets(const msg::ViewPlanRequest& request);
msg::ViewCandidate to_msg(const nbv::ViewCandidate& candidate);

}  // namespace vantage::nbv_node
