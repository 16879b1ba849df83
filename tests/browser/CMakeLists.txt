# The run report in a real browser (label browser): headless Chromium (Debian's chromium) opens the
# report of the system test's short bunny run (copied, or a 3-view run of its own when the system
# test has not run) rendered by this build's vantage_report, and check.mjs (playwright-core over the
# DevTools protocol, npm ci into node_modules/ by deploy/install_deps.sh) asserts no JavaScript
# error, no failed or off-page request, a drawn 3D canvas and a page within the viewport; a second
# test shows the check fails on the same page with a JavaScript error injected.
vantage_require_targets(vantage_report vantage_launch)
vantage_require_npm(${CMAKE_CURRENT_SOURCE_DIR} playwright-core)
find_program(VANTAGE_CHROMIUM NAMES chromium REQUIRED)
set(browser_run ${CMAKE_CURRENT_BINARY_DIR}/run)
add_test(NAME Browser.PrepareTheReport
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/prepare.sh ${CMAKE_RUNTIME_OUTPUT_DIRECTORY}
                 ${CMAKE_BINARY_DIR}/tests/system/short_run ${browser_run})
set_tests_properties(Browser.PrepareTheReport PROPERTIES LABELS browser TIMEOUT 600 FIXTURES_SETUP browser_report
                     DEPENDS System.ShortRunOfEveryProcessOnTheBunny)
add_test(NAME Browser.ReportOpensCleanlyWithItsThreeDView
         COMMAND ${VANTAGE_NODE_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check.mjs ${browser_run}/report.html
                 --screenshot ${browser_run}/view3d.png)
add_test(NAME Browser.CheckReportsAJavaScriptError
         COMMAND ${VANTAGE_NODE_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check.mjs --inject-error ${browser_run}/report.html)
set_tests_properties(Browser.ReportOpensCleanlyWithItsThreeDView Browser.CheckReportsAJavaScriptError PROPERTIES
                     LABELS browser TIMEOUT 180 FIXTURES_REQUIRED browser_report
                     ENVIRONMENT VANTAGE_CHROMIUM=${VANTAGE_CHROMIUM})
