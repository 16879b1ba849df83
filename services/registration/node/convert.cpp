#include "convert.hpp"

#include <fmt/format.h>

#include "vantage/dds/convert.hpp"

namespace vantage::registration::node {

msg::RegistrationStatus to_msg_status(const ScanResult& r) {
  switch (r.status) {
    case ScanStatus::kModelInitialised: return msg::kRegistrationFirstScan;
    case ScanStatus::kRegistered: return msg::kRegistrationOk;
    default: break;
  }
  switch (r.reason) {
    case FailureReason::kInvalidInput:
    case FailureReason::kTooFewPoints: return msg::kRegistrationBadInput;
    case FailureReason::kLowOverlap: return msg::kRegistrationLowOverlap;
    default: return msg::kRegistrationFailed;
  }
}

msg::RegisteredScan to_msg(const msg::Header& header, const ScanResult& r) {
  msg::RegisteredScan m;
  m.header(header);
  m.status(to_msg_status(r));
  std::string reason = r.reason == FailureReason::kNone
                           ? std::string(to_string(r.status))
                           : fmt::format("{} ({}{}): {}", to_string(r.status), to_string(r.reason), r.retried ? ", retried" : "",
                                         r.reason_text);
  if (reason.size() > 255) reason.resize(255);  // the IDL bound; cut here, visibly, not by the middleware
  m.reason(reason);
  m.T_world_sensor(dds::to_msg(r.T_world_sensor));
  m.fitness_rmse_m(r.rmse_m);
  m.inlier_fraction(r.overlap);
  m.model_version(r.model_version);
  return m;
}

msg::ModelUpdate to_msg(const msg::Header& header, const ModelUpdate& u) {
  msg::ModelUpdate m;
  m.header(header);
  m.base_model_version(u.base_version);
  m.model_version(u.new_version);
  m.points().reserve(u.changed.size());
  for (const auto& p : u.changed) {
    msg::ModelPoint q;
    q.id(p.id);
    q.position_m({p.position_m.x(), p.position_m.y(), p.position_m.z()});
    q.normal({p.normal.x(), p.normal.y(), p.normal.z()});
    m.points().push_back(q);
  }
  return m;
}

Aabb roi_box(const scene::RegionOfInterest& roi) {
  const Eigen::Vector3d half = roi.half_extents_m ? *roi.half_extents_m : Eigen::Vector3d::Constant(roi.radius_m);
  return {roi.center_m - half, roi.center_m + half};
}

}  // namespace vantage::registration::node
