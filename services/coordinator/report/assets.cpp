#include "vantage/report/assets.hpp"

// The files as they are, by the assembler (.incbin): no generated source, no size limit of a
// string literal. Paths come from the build (CMakeLists.txt).
asm(R"(
  .pushsection .rodata
  .balign 16
  .global vantage_report_css_begin, vantage_report_css_end, vantage_report_js_begin, vantage_report_js_end
  .hidden vantage_report_css_begin, vantage_report_css_end, vantage_report_js_begin, vantage_report_js_end
vantage_report_css_begin:
  .incbin ")" VANTAGE_REPORT_CSS R"("
vantage_report_css_end:
  .balign 16
vantage_report_js_begin:
  .incbin ")" VANTAGE_REPORT_SCRIPT R"("
vantage_report_js_end:
  .popsection
)");

extern "C" const char vantage_report_css_begin[], vantage_report_css_end[], vantage_report_js_begin[],
    vantage_report_js_end[];

namespace vantage::report {

std::string_view style_sheet() {
  return {vantage_report_css_begin, static_cast<std::size_t>(vantage_report_css_end - vantage_report_css_begin)};
}

std::string_view view_script() {
  return {vantage_report_js_begin, static_cast<std::size_t>(vantage_report_js_end - vantage_report_js_begin)};
}

}  // namespace vantage::report
