#pragma once
// Maps each generated message type to its fastddsgen PubSubType, so the typed Writer<T> and
// Reader<T> can register it. Includes every generated header: include it only in DDS nodes.

#include <vantage/msg/armPubSubTypes.h>
#include <vantage/msg/commonPubSubTypes.h>
#include <vantage/msg/mapPubSubTypes.h>
#include <vantage/msg/modelPubSubTypes.h>
#include <vantage/msg/motionPubSubTypes.h>
#include <vantage/msg/nbvPubSubTypes.h>
#include <vantage/msg/sensorPubSubTypes.h>
#include <vantage/msg/statusPubSubTypes.h>

namespace vantage::dds {

template <typename T>
struct TypeSupportOf;  // specialised below for every top-level message

#define VANTAGE_DDS_TYPE(Name)                      \
  template <>                                       \
  struct TypeSupportOf<msg::Name> {                 \
    using PubSub = msg::Name##PubSubType;           \
    static constexpr const char* kName = #Name;     \
  };

VANTAGE_DDS_TYPE(JointState)
VANTAGE_DDS_TYPE(JointTrajectory)
VANTAGE_DDS_TYPE(MotionResult)
VANTAGE_DDS_TYPE(ScanRequest)
VANTAGE_DDS_TYPE(RangeImage)
VANTAGE_DDS_TYPE(MapDelta)
VANTAGE_DDS_TYPE(MapSnapshot)
VANTAGE_DDS_TYPE(RegisteredScan)
VANTAGE_DDS_TYPE(ModelUpdate)
VANTAGE_DDS_TYPE(ViewPlanRequest)
VANTAGE_DDS_TYPE(ViewCandidates)
VANTAGE_DDS_TYPE(PlanRequest)
VANTAGE_DDS_TYPE(PlanResult)
VANTAGE_DDS_TYPE(ServiceStatus)

#undef VANTAGE_DDS_TYPE

}  // namespace vantage::dds
