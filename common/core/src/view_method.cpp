#include "vantage/core/view_method.hpp"

namespace vantage {

std::string_view to_string(ViewMethod method) {
  for (const auto& [m, name] : kViewMethodNames)
    if (m == method) return name;
  return "unknown";
}

Expected<ViewMethod> parse_view_method(std::string_view name) {
  std::string accepted;
  for (const auto& [m, known] : kViewMethodNames) {
    if (known == name) return m;
    accepted += (accepted.empty() ? "" : ", ") + std::string(known);
  }
  return fail(ErrorCode::kInvalidArgument, "unknown view method '" + std::string(name) + "' (accepted: " + accepted + ")");
}

std::string view_method_problem(const std::string& name) {
  auto method = parse_view_method(name);
  return method ? std::string() : method.error().message;
}

}  // namespace vantage
