// Every IDL message type from raw CDR bytes: the first byte picks the type (modulo 14, in
// vantage::dds::types.hpp's order), the rest is the sample as it travels (encapsulation header
// first). Deserialised as Reader<T> does, then validate(); a range image that passes is also
// converted to the sensor model's type, as its consumers do.
#include <cstddef>
#include <cstdint>
#include <span>

#include "vantage/dds/convert.hpp"
#include "vantage/dds/raw.hpp"
#include "vantage/dds/validate.hpp"

namespace {

template <typename T>
void decode(std::span<const std::uint8_t> bytes) {
  auto message = vantage::dds::from_cdr<T>(bytes);
  if (!message) return;
  if (!vantage::dds::validate(*message)) return;
  if constexpr (std::is_same_v<T, vantage::msg::RangeImage>) {
    (void)vantage::dds::to_range_image(*message);
  }
  if constexpr (std::is_same_v<T, vantage::msg::JointState>) {
    (void)vantage::dds::from_msg(*message);
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  namespace msg = vantage::msg;
  const std::span<const std::uint8_t> bytes(data + 1, size - 1);
  switch (data[0] % 14) {
    case 0: decode<msg::JointState>(bytes); break;
    case 1: decode<msg::JointTrajectory>(bytes); break;
    case 2: decode<msg::MotionResult>(bytes); break;
    case 3: decode<msg::ScanRequest>(bytes); break;
    case 4: decode<msg::RangeImage>(bytes); break;
    case 5: decode<msg::MapDelta>(bytes); break;
    case 6: decode<msg::MapSnapshot>(bytes); break;
    case 7: decode<msg::RegisteredScan>(bytes); break;
    case 8: decode<msg::ModelUpdate>(bytes); break;
    case 9: decode<msg::ViewPlanRequest>(bytes); break;
    case 10: decode<msg::ViewCandidates>(bytes); break;
    case 11: decode<msg::PlanRequest>(bytes); break;
    case 12: decode<msg::PlanResult>(bytes); break;
    default: decode<msg::ServiceStatus>(bytes); break;
  }
  return 0;
}
