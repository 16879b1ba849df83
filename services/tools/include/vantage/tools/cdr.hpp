#pragma once
// Generated Vantage messages to and from CDR payloads (with the encapsulation header, as on the
// wire and in MCAP), and each top-level type's JSON. Includes every generated header.

#include <cstddef>
#include <cstring>
#include <span>
#include <vector>

#include <fastdds/rtps/common/SerializedPayload.h>
#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "vantage/core/error.hpp"
#include "vantage/dds/types.hpp"
#include "vantage/tools/msg_json.hpp"

namespace vantage::tools {

template <typename T>
std::vector<std::byte> to_cdr(const T& message) {
  typename dds::TypeSupportOf<T>::PubSub type;
  auto* data = const_cast<T*>(&message);  // the generated API takes void*; serialize() does not modify it
  eprosima::fastrtps::rtps::SerializedPayload_t payload(type.getSerializedSizeProvider(data)());
  if (!type.serialize(data, &payload)) return {};
  std::vector<std::byte> out(payload.length);
  std::memcpy(out.data(), payload.data, payload.length);
  return out;
}

template <typename T>
Expected<T> from_cdr(std::span<const std::byte> bytes) {
  typename dds::TypeSupportOf<T>::PubSub type;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(static_cast<std::uint32_t>(bytes.size()));
  std::memcpy(payload.data, bytes.data(), bytes.size());
  payload.length = static_cast<std::uint32_t>(bytes.size());
  T message;
  bool ok = false;
  try {
    ok = type.deserialize(&payload, &message);
  } catch (const std::exception&) {
    ok = false;  // Fast CDR throws on a payload cut short
  }
  if (!ok) {
    return fail(ErrorCode::kInvalidArgument, fmt::format("{} bytes do not deserialise as vantage::msg::{}", bytes.size(),
                                                         dds::TypeSupportOf<T>::kName));
  }
  return message;
}

nlohmann::ordered_json to_json(const msg::JointState& m, const JsonOptions& o);
nlohmann::ordered_json to_json(const msg::JointTrajectory& m, const JsonOptions& o);
nlohmann::ordered_json to_json(const msg::MotionResult& m, const JsonOptions& o);
nlohmann::ordered_json to_json(const msg::ScanRequest& m, const JsonOptions& o);
nlohmann::ordered_json to_json(const msg::RangeImage& m, const JsonOptions& o);
nlohmann::ordered_json to_json(const msg::MapDelta& m, const JsonOptions& o);
nlohmann::ordered_json to_json(const msg::MapSnapshot& m, const JsonOptions& o);
nlohmann::ordered_json to_json(const msg::RegisteredScan& m, const JsonOptions& o);
nlohmann::ordered_json to_json(const msg::ModelUpdate& m, const JsonOptions& o);
nlohmann::ordered_json to_json(const msg::ViewPlanRequest& m, const JsonOptions& o);
nlohmann::ordered_json to_json(const msg::ViewCandidates& m, const JsonOptions& o);
nlohmann::ordered_json to_json(const msg::PlanRequest& m, const JsonOptions& o);
nlohmann::ordered_json to_json(const msg::PlanResult& m, const JsonOptions& o);
nlohmann::ordered_json to_json(const msg::ServiceStatus& m, const JsonOptions& o);

}  // namespace vantage::tools
