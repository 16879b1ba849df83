#pragma once
// The view planners, by the one set of names a user gives (command lines, settings files, the
// report): the paper's target-cone search, volumetric information gain and random views. Parsed
// here only; at each node the value crosses as the ViewPlanRequest's method (idl/nbv.idl),
// converted once by dds::to_msg / dds::from_msg.

#include <array>
#include <cstdint>
#include <string>
#include <string_view>
#include <utility>

#include "vantage/core/error.hpp"

namespace vantage {

enum class ViewMethod : std::uint8_t {
  kPaper = 0,       ///< the paper's target-cone search (Algorithm 1)
  kRandom = 1,      ///< random viewpoints whose cone contains the ROI centre
  kVolumetric = 2,  ///< unknown voxels visible from the view, on a sample of V (information gain)
};

/// Every method with its name, in the order help texts list them.
inline constexpr std::array<std::pair<ViewMethod, std::string_view>, 3> kViewMethodNames = {{
    {ViewMethod::kPaper, "paper"},
    {ViewMethod::kVolumetric, "volumetric"},
    {ViewMethod::kRandom, "random"},
}};

std::string_view to_string(ViewMethod method);
/// "paper", "volumetric" or "random"; anything else (the old target_cones, information_gain too)
/// is kInvalidArgument naming the accepted ones.
Expected<ViewMethod> parse_view_method(std::string_view name);
/// Empty when `name` is a view method, else parse_view_method's message: a CLI11 validator
/// (`->check(CLI::Validator(view_method_problem, "METHOD"))`).
std::string view_method_problem(const std::string& name);

}  // namespace vantage
