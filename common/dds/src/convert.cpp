#include "vantage/dds/convert.hpp"

#include <chrono>
#include <cmath>
#include <optional>
#include <stdexcept>
#include <utility>

#include <Eigen/Geometry>
#include <fmt/format.h>

#include "vantage/dds/validate.hpp"

namespace vantage::dds {
namespace {

std::unexpected<Error> with_context(std::string_view what, const Error& error) {
  return fail(error.code, fmt::format("{}: {}", what, error.message));
}

void check_length(std::string_view field, std::string_view value) {
  if (value.size() > msg::kMaxIdLength) {
    throw std::length_error(fmt::format("{} '{}' is longer than {} characters", field, value, msg::kMaxIdLength));
  }
}

}  // namespace

std::uint64_t now_ns() {
  return static_cast<std::uint64_t>(
      std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch()).count());
}

msg::Header make_header(std::string_view run_id, std::uint64_t scan_sequence, std::string_view frame_id,
                        std::uint64_t stamp_ns) {
  check_length("run_id", run_id);
  check_length("frame_id", frame_id);
  msg::Header h;
  h.run_id(std::string(run_id));
  h.scan_sequence(scan_sequence);
  h.stamp_ns(stamp_ns);
  h.frame_id(std::string(frame_id));
  return h;
}

Expected<HeaderData> from_msg(const msg::Header& header) {
  if (auto ok = validate(header); !ok) return with_context("header", ok.error());
  return HeaderData{header.run_id().to_string(), header.scan_sequence(), header.stamp_ns(), header.frame_id().to_string()};
}

Expected<geometry::Pose> to_pose(const msg::Pose& pose) {
  if (auto ok = validate(pose); !ok) return std::unexpected(ok.error());
  const auto& q = pose.orientation();
  const Eigen::Quaterniond rotation = Eigen::Quaterniond(q.w(), q.x(), q.y(), q.z()).normalized();
  geometry::Pose result = geometry::Pose::Identity();
  result.linear() = rotation.toRotationMatrix();
  result.translation() = to_eigen(pose.position());
  return result;
}

Eigen::Vector3d to_eigen(const msg::Vector3& v) { return {v.x(), v.y(), v.z()}; }

msg::Vector3 to_msg(const Eigen::Vector3d& v) {
  msg::Vector3 m;
  m.x(v.x());
  m.y(v.y());
  m.z(v.z());
  return m;
}

msg::Pose to_msg(const geometry::Pose& pose) {
  const Eigen::Quaterniond q = Eigen::Quaterniond(pose.rotation()).normalized();
  msg::Pose m;
  m.position(to_msg(Eigen::Vector3d(pose.translation())));
  m.orientation().x(q.x());
  m.orientation().y(q.y());
  m.orientation().z(q.z());
  m.orientation().w(q.w());
  return m;
}

Joints to_joints(const std::array<double, kNumJoints>& values) { return Eigen::Map<const Joints>(values.data()); }

std::array<double, kNumJoints> to_array(const Joints& joints) {
  std::array<double, kNumJoints> a{};
  Eigen::Map<Joints>(a.data()) = joints;
  return a;
}

Expected<JointStateData> from_msg(const msg::JointState& message) {
  if (auto ok = validate(message); !ok) return with_context("joint state", ok.error());
  auto header = from_msg(message.header());
  if (!header) return std::unexpected(header.error());
  return JointStateData{*header, to_joints(message.positions_rad()), to_joints(message.velocities_rad_s())};
}

msg::JointState to_msg(const msg::Header& header, const Joints& positions_rad, const Joints& velocities_rad_s) {
  msg::JointState m;
  m.header(header);
  m.positions_rad(to_array(positions_rad));
  m.velocities_rad_s(to_array(velocities_rad_s));
  return m;
}

Expected<sensor_model::RangeImage> to_range_image(const msg::RangeImage& message) {
  if (auto ok = validate(message); !ok) return with_context("range image", ok.error());
  sensor_model::RangeImage image;
  image.sequence = message.header().scan_sequence();
  image.stamp_s = static_cast<double>(message.header().stamp_ns()) * 1e-9;
  image.spec.width = static_cast<int>(message.width());
  image.spec.height = static_cast<int>(message.height());
  image.spec.fov_rad = message.fov_rad();
  image.spec.min_range_m = message.min_range_m();
  image.spec.max_range_m = message.max_range_m();
  image.ranges_m = message.ranges_m();
  auto pose = to_pose(message.T_world_sensor());
  if (!pose) return with_context("range image T_world_sensor", pose.error());
  image.T_world_sensor = *pose;
  image.joints_rad = to_joints(message.joints_rad());
  if (auto ok = image.validate(); !ok) return with_context("range image", ok.error());
  return image;
}

Expected<msg::RangeImage> to_msg(const sensor_model::RangeImage& image, std::string_view run_id,
                                 std::string_view frame_id, std::uint64_t request_id) {
  if (auto ok = image.validate(); !ok) return with_context("range image", ok.error());
  if (image.ranges_m.size() > msg::kMaxRangePixels) {
    return fail(ErrorCode::kInvalidArgument, fmt::format("range image of {} pixels exceeds the IDL bound {}",
                                                         image.ranges_m.size(), msg::kMaxRangePixels));
  }
  if (!(std::isfinite(image.stamp_s) && image.stamp_s >= 0.0)) {
    return fail(ErrorCode::kInvalidArgument, fmt::format("range image stamp_s = {} must be finite and >= 0", image.stamp_s));
  }
  if (run_id.size() > msg::kMaxIdLength || frame_id.size() > msg::kMaxIdLength) {
    return fail(ErrorCode::kInvalidArgument, "run_id or frame_id longer than msg::kMaxIdLength");
  }
  msg::RangeImage m;
  m.header(make_header(run_id, image.sequence, frame_id, static_cast<std::uint64_t>(std::llround(image.stamp_s * 1e9))));
  m.request_id(request_id);
  m.width(static_cast<std::uint32_t>(image.spec.width));
  m.height(static_cast<std::uint32_t>(image.spec.height));
  m.angular_model(msg::kEquidistantCone);
  m.fov_rad(image.spec.fov_rad);
  m.min_range_m(image.spec.min_range_m);
  m.max_range_m(image.spec.max_range_m);
  m.ranges_m(image.ranges_m);
  m.T_world_sensor(to_msg(image.T_world_sensor));
  m.joints_rad(to_array(image.joints_rad));
  return m;
}

namespace {
// An enum that crosses a message one value for one value: its table, read either way round.
template <typename Core, typename Message, std::size_t N>
std::optional<Message> message_of(const std::pair<Core, Message> (&table)[N], Core value) {
  for (const auto& [core, message] : table)
    if (core == value) return message;
  return std::nullopt;
}
template <typename Core, typename Message, std::size_t N>
std::optional<Core> core_of(const std::pair<Core, Message> (&table)[N], Message value) {
  for (const auto& [core, message] : table)
    if (message == value) return core;
  return std::nullopt;
}

constexpr std::pair<PlanStatus, msg::PlanStatus> kPlanStatuses[] = {
    {PlanStatus::kOk, msg::kPlanOk},
    {PlanStatus::kNoIk, msg::kPlanNoIk},
    {PlanStatus::kGoalsInCollision, msg::kPlanAllGoalsInCollision},
    {PlanStatus::kGoalsUnknown, msg::kPlanGoalsUnknown},
    {PlanStatus::kUnreachable, msg::kPlanUnreachable},
    {PlanStatus::kTimeout, msg::kPlanTimeout},
    {PlanStatus::kStartInvalid, msg::kPlanStartInCollision},
    {PlanStatus::kInvalidRequest, msg::kPlanBadRequest},
    {PlanStatus::kNothingToExplore, msg::kPlanNothingToExplore},
    {PlanStatus::kVersionUnavailable, msg::kPlanVersionUnavailable},
    {PlanStatus::kFailed, msg::kPlanFailed},
};

constexpr std::pair<ViewMethod, msg::ViewPlanMethod> kViewMethods[] = {
    {ViewMethod::kPaper, msg::kMethodPaper},
    {ViewMethod::kVolumetric, msg::kMethodUnknownVolume},
    {ViewMethod::kRandom, msg::kMethodRandom},
};
}  // namespace

msg::PlanStatus to_msg(PlanStatus status) { return message_of(kPlanStatuses, status).value_or(msg::kPlanFailed); }

PlanStatus from_msg(msg::PlanStatus status) { return core_of(kPlanStatuses, status).value_or(PlanStatus::kFailed); }

msg::PlanMode to_msg(ExploreWeights weights) {
  return weights == ExploreWeights::kViewsOnly ? msg::kPlanExploreForViews : msg::kPlanExplore;
}

std::optional<ExploreWeights> explore_weights_of(msg::PlanMode mode) {
  switch (mode) {
    case msg::kPlanExplore: return ExploreWeights::kViewsAndRoadmap;
    case msg::kPlanExploreForViews: return ExploreWeights::kViewsOnly;
    case msg::kPlanToViews:
    case msg::kPlanSweep: break;
  }
  return std::nullopt;
}

// Every ViewMethod is in the table, so value_or's paper is never taken.
msg::ViewPlanMethod to_msg(ViewMethod method) { return message_of(kViewMethods, method).value_or(msg::kMethodPaper); }

Expected<ViewMethod> from_msg(msg::ViewPlanMethod method) {
  if (auto core = core_of(kViewMethods, method)) return *core;
  if (method == msg::kMethodBruteForce)
    return fail(ErrorCode::kInvalidArgument, "method brute force is a reference for benchmarks (tests/bench/nbv), not served");
  return fail(ErrorCode::kInvalidArgument, "unknown view plan method " + std::to_string(static_cast<int>(method)));
}

}  // namespace vantage::dds
