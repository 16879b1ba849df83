#pragma once
// The IDL files as embedded at build time (the generated embedded_idl.cpp defines this).

#include <string_view>
#include <vector>

namespace vantage::idl::detail {

struct EmbeddedIdl {
  std::string_view name;
  std::string_view text;
};

const std::vector<EmbeddedIdl>& embedded_idl();

}  // namespace vantage::idl::detail
