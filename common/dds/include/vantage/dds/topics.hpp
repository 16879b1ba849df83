#pragma once
// Every topic of the pipeline in one place: its name, its message type and its QoS role. The role
// names the XML profiles "<role>.writer" / "<role>.reader" in config/dds/profiles.xml. Keep the
// table in docs/architecture.md and topics::for_each in step with this file.

#include <string_view>

namespace vantage::msg {
class JointState;
class JointTrajectory;
class MotionResult;
class ScanRequest;
class RangeImage;
class MapDelta;
class MapSnapshot;
class RegisteredScan;
class ModelUpdate;
class ViewPlanRequest;
class ViewCandidates;
class PlanRequest;
class PlanResult;
class ServiceStatus;
}  // namespace vantage::msg

namespace vantage::dds {

/// QoS roles; each is a pair of profiles in config/dds/profiles.xml.
namespace role {
inline constexpr std::string_view kSensorData = "sensor_data";   ///< reliable, KEEP_ALL (range images)
inline constexpr std::string_view kMapSnapshot = "map_snapshot"; ///< reliable, TRANSIENT_LOCAL, last 1
inline constexpr std::string_view kMapDelta = "map_delta";       ///< reliable, TRANSIENT_LOCAL, last 32
inline constexpr std::string_view kEvent = "event";              ///< reliable, volatile, last 64
inline constexpr std::string_view kCommand = "command";          ///< reliable, volatile, last 16
inline constexpr std::string_view kState = "state";              ///< reliable, TRANSIENT_LOCAL, last 8
inline constexpr std::string_view kStatus = "status";            ///< liveliness AUTOMATIC, lease 3 s
}  // namespace role

/// A topic: its DDS name and QoS role, typed by its message so a Writer<T> cannot be made for the
/// wrong topic.
template <typename T>
struct Topic {
  using Message = T;
  std::string_view name;
  std::string_view role;
};

namespace topics {
// name                                                                        producer -> consumers
inline constexpr Topic<msg::JointState> kJointState{"vantage/arm/joint_state", role::kState};            // arm -> sensor, coordinator, recorder
// Simulation only: the arm's TRUE joint state (ground truth), from which sensor_sim casts its rays
// while it stamps the measured pose. No planner, mapping or registration process may read it.
inline constexpr Topic<msg::JointState> kTrueJointState{"vantage/sim/true_joint_state", role::kState};   // arm_sim -> sensor_sim
inline constexpr Topic<msg::JointTrajectory> kTrajectory{"vantage/arm/trajectory", role::kCommand};      // coordinator -> arm
inline constexpr Topic<msg::MotionResult> kMotionResult{"vantage/arm/motion_result", role::kEvent};      // arm -> coordinator
inline constexpr Topic<msg::ScanRequest> kScanRequest{"vantage/sensor/scan_request", role::kCommand};    // coordinator -> sensor
inline constexpr Topic<msg::RangeImage> kRangeImage{"vantage/sensor/range_image", role::kSensorData};    // sensor -> mapping, registration, nbv, coordinator
inline constexpr Topic<msg::MapDelta> kMapDelta{"vantage/map/delta", role::kMapDelta};                  // mapping -> nbv, motion
inline constexpr Topic<msg::MapSnapshot> kMapSnapshot{"vantage/map/snapshot", role::kMapSnapshot};      // mapping -> nbv, motion
inline constexpr Topic<msg::RegisteredScan> kRegisteredScan{"vantage/model/registered_scan", role::kEvent};  // registration -> mapping, nbv, coordinator
inline constexpr Topic<msg::ModelUpdate> kModelUpdate{"vantage/model/update", role::kEvent};             // registration -> nbv
inline constexpr Topic<msg::ViewPlanRequest> kViewPlanRequest{"vantage/nbv/request", role::kCommand};    // coordinator -> nbv
inline constexpr Topic<msg::ViewCandidates> kViewCandidates{"vantage/nbv/candidates", role::kEvent};     // nbv -> coordinator
inline constexpr Topic<msg::PlanRequest> kPlanRequest{"vantage/motion/request", role::kCommand};         // coordinator -> motion
inline constexpr Topic<msg::PlanResult> kPlanResult{"vantage/motion/result", role::kEvent};              // motion -> coordinator
inline constexpr Topic<msg::ServiceStatus> kStatus{"vantage/status", role::kStatus};                     // every service -> coordinator, monitor

/// Calls `f(topic)` for every topic above, in this order (the recorder subscribes to each).
template <typename F>
void for_each(F&& f) {
  f(kJointState);
  f(kTrueJointState);
  f(kTrajectory);
  f(kMotionResult);
  f(kScanRequest);
  f(kRangeImage);
  f(kMapDelta);
  f(kMapSnapshot);
  f(kRegisteredScan);
  f(kModelUpdate);
  f(kViewPlanRequest);
  f(kViewCandidates);
  f(kPlanRequest);
  f(kPlanResult);
  f(kStatus);
}
inline constexpr int kCount = 15;
}  // namespace topics

}  // namespace vantage::dds
