add_library(coordinator_core src/coordinator.cpp src/report.cpp src/report_html.cpp src/report_plots.cpp src/report_view.cpp
                            src/render.cpp)
add_library(vantage::coordinator_core ALIAS coordinator_core)
target_include_directories(coordinator_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(coordinator_core PUBLIC vantage::core vantage::geometry vantage::kinematics PRIVATE fmt::fmt ZLIB::ZLIB nlohmann_json::nlohmann_json vantage::warnings)
