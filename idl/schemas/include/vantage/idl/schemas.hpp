#pragma once
// The IDL text of every Vantage message type, embedded at build time from idl/*.idl, for MCAP
// Schema records (encoding "omgidl"): one self-contained text per type, as Foxglove's OMG IDL
// parser needs it (every file the type depends on, in dependency order, without #include and
// include-guard lines).

#include <string>
#include <string_view>
#include <vector>

#include "vantage/core/error.hpp"

namespace vantage::idl {

/// The MCAP schema encoding of schema_idl()'s texts.
inline constexpr std::string_view kSchemaEncoding = "omgidl";

/// For a fully qualified type name ("vantage::msg::RangeImage"): the IDL files that define it and
/// the types it uses, concatenated in dependency order. "" for a name no IDL file defines.
std::string schema_idl(std::string_view type_name);
/// The same, with an error naming the type when no IDL file defines it.
Expected<std::string> find_schema_idl(std::string_view type_name);

/// Every struct, enum and union the IDL files define, fully qualified, sorted.
std::vector<std::string> type_names();

/// An embedded file: its name (e.g. "sensor.idl") and its text as in idl/.
struct IdlFile {
  std::string_view name;
  std::string_view text;
};
std::vector<IdlFile> idl_files();

}  // namespace vantage::idl
