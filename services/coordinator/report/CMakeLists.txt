# The page's style sheet (web/report.css) and the 3D view's script: web/report.js with three.js and
# its OrbitControls (web/node_modules, installed by deploy/install_deps.sh from package-lock.json),
# bundled and minified by esbuild at build time. Both are embedded into vantage_report (assets.cpp),
# which writes them into report.html: the page opens offline, one file.
set(VANTAGE_REPORT_WEB ${CMAKE_CURRENT_SOURCE_DIR}/web)
set(VANTAGE_REPORT_BUNDLE ${CMAKE_CURRENT_BINARY_DIR}/report_bundle.js)
set(VANTAGE_REPORT_ESBUILD ${VANTAGE_REPORT_WEB}/node_modules/.bin/esbuild)
# Required: a report without its 3D view is not the report.
vantage_require_npm(${VANTAGE_REPORT_WEB} three esbuild)
add_custom_command(
  OUTPUT ${VANTAGE_REPORT_BUNDLE}
  COMMAND ${VANTAGE_REPORT_ESBUILD} ${VANTAGE_REPORT_WEB}/report.js --bundle --minify --format=iife --target=es2020
          --log-level=warning --outfile=${VANTAGE_REPORT_BUNDLE}
  DEPENDS ${VANTAGE_REPORT_WEB}/report.js ${VANTAGE_REPORT_WEB}/package-lock.json
  COMMENT "Bundling the report's 3D view (three.js, esbuild)"
  VERBATIM)
add_custom_target(report_bundle DEPENDS ${VANTAGE_REPORT_BUNDLE})

add_library(report_assets STATIC assets.cpp)
add_library(vantage::report_assets ALIAS report_assets)
target_include_directories(report_assets PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_definitions(report_assets PRIVATE VANTAGE_REPORT_CSS="${VANTAGE_REPORT_WEB}/report.css"
                                                 VANTAGE_REPORT_SCRIPT="${VANTAGE_REPORT_BUNDLE}")
set_source_files_properties(assets.cpp PROPERTIES OBJECT_DEPENDS "${VANTAGE_REPORT_WEB}/report.css;${VANTAGE_REPORT_BUNDLE}")
add_dependencies(report_assets report_bundle)
target_link_libraries(report_assets PRIVATE vantage::warnings)

add_executable(vantage_report main.cpp)
target_link_libraries(vantage_report PRIVATE coordinator_core report_assets evaluator_core vantage::scene vantage::robot
                      vantage::map vantage::logging vantage::mcap nlohmann_json::nlohmann_json CLI11::CLI11 fmt::fmt
                      vantage::warnings)
