#pragma once
// The report page's style sheet and the 3D view's script (three.js bundled with report.js),
// embedded into the program at build time (services/coordinator/report/CMakeLists.txt).

#include <string_view>

namespace vantage::report {

std::string_view style_sheet();
/// Empty when the build had no three.js (the page then has no 3D view).
std::string_view view_script();

}  // namespace vantage::report
