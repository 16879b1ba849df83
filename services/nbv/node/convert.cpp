#include "convert.hpp"

#include <cmath>
#include <string>

#include "vantage/dds/convert.hpp"

namespace vantage::nbv_node {

Expected<std::vector<nbv::SearchTarget>> to_targets(const msg::ViewPlanRequest& request) {
  std::vector<nbv::SearchTarget> out;
  out.reserve(request.targets().size());
  for (std::size_t i = 0; i < request.targets().size(); ++i) {
    const auto& t = request.targets()[i];
    const Eigen::Vector3d p = dds::to_eigen(t.position_m());
    const Eigen::Vector3d n = dds::to_eigen(t.normal());
    if (!p.allFinite()) return fail(ErrorCode::kInvalidArgument, "target " + std::to_string(i) + ": non-finite position");
    if (!n.allFinite() || std::fabs(n.norm() - 1.0) > 1e-3)
      return fail(ErrorCode::kInvalidArgument, "target " + std::to_string(i) + ": normal is not a unit vector");
    out.push_back({p, n.normalized()});
  }
  return out;
}

msg::ViewCandidate to_msg(const nbv::ViewCandidate& c) {
  msg::ViewCandidate m;
  m.T_world_sensor(dds::to_msg(c.T_world_sensor));
  m.viewing_axis(dds::to_msg(c.axis));
  m.roll_free(c.roll_free);
  m.score(c.score);
  m.target_count(c.count);
  m.overlap_fraction(std::isfinite(c.overlap_fraction) ? c.overlap_fraction : 0.0);
  return m;
}

}  // namespace vantage::nbv_node
