add_library(vantage_core src/error.cpp src/files.cpp src/plan_status.cpp src/process.cpp src/view_method.cpp src/work_clock.cpp)
add_library(vantage::core ALIAS vantage_core)
target_include_directories(vantage_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
# Eigen for vantage/core/joints.hpp (header-only).
target_link_libraries(vantage_core PUBLIC Eigen3::Eigen PRIVATE vantage::warnings)
set_target_properties(vantage_core PROPERTIES POSITION_INDEPENDENT_CODE ON)
