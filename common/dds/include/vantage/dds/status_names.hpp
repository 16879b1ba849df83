#pragma once
// The names one process publishes on vantage/status and another reads: each service's name
// (ServiceStatus::service) and the stages whose timing the coordinator takes into its record
// (ServiceStatus::stages). Defined once here, so that a renamed stage is a compile error at the
// reader, not a silent 0 in Table I.

#include <string_view>

namespace vantage::dds::status_names {

// Services, as their heartbeats name them (the process of "sensor" is vantage_sensor_sim or the
// SCIP driver, of "arm" vantage_arm_sim or a real arm's driver).
inline constexpr std::string_view kArm = "arm";
inline constexpr std::string_view kSensor = "sensor";
inline constexpr std::string_view kMapping = "mapping";
inline constexpr std::string_view kRegistration = "registration";
inline constexpr std::string_view kNbv = "nbv";
inline constexpr std::string_view kMotion = "motion";
inline constexpr std::string_view kCoordinator = "coordinator";

// Stages the coordinator reads (Table I's rows).
inline constexpr std::string_view kStageIntegrate = "integrate";            ///< mapping: one scan into the map
inline constexpr std::string_view kStageUpdateTargets = "update_targets";   ///< nbv: the targets after a scan
inline constexpr std::string_view kStageRoadmapUpdate = "roadmap_update";   ///< motion: the roadmap after a map delta

}  // namespace vantage::dds::status_names
