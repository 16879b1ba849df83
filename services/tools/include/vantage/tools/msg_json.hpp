#pragma once
// Vantage messages as JSON, for vantage_mcap cat and for the reference-reader test's expected
// values: a CDR payload (with its 4-byte encapsulation header, as DDS sends it and MCAP stores it)
// decoded with the generated PubSubType of its schema name, and each type's fields by IDL name.

#include <cstddef>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "vantage/core/error.hpp"

namespace vantage::tools {

enum class JsonStyle {
  kHuman,  ///< enums by enumerator name, uint64 as numbers, long arrays summarised unless `full`
  kExact,  ///< what Foxglove's CDR reader gives: enums as numbers, uint64 as decimal strings, all values
};

struct JsonOptions {
  JsonStyle style = JsonStyle::kHuman;
  bool full = false;              ///< kHuman: print every element of long arrays
  std::size_t preview = 8;        ///< kHuman: elements shown of an array longer than `summarise_above`
  std::size_t summarise_above = 16;
};
// Non-finite floats are the strings "nan", "inf", "-inf" in both styles (JSON has no such numbers);
// float32 values are written as the double they widen to, so a reader compares them exactly.

/// The top-level message types (fully qualified, e.g. "vantage::msg::RangeImage").
std::vector<std::string> message_types();
bool is_message_type(std::string_view type_name);

/// Decodes `payload` as `type_name`; an error names the type and why (unknown type, or the bytes
/// do not deserialise, e.g. cut short).
Expected<nlohmann::ordered_json> cdr_to_json(std::string_view type_name, std::span<const std::byte> payload,
                                     const JsonOptions& options = {});

}  // namespace vantage::tools
