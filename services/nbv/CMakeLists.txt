# NBV: the paper's target-driven search over the 5-D viewpoint space (nbv_core) and its node.
find_package(nanoflann REQUIRED)

add_library(nbv_core
  core/src/viewpoint_space.cpp
  core/src/occlusion.cpp
  core/src/search.cpp
  core/src/targets.cpp
  core/src/normals.cpp
  core/src/candidates.cpp
  core/src/planner.cpp
  core/src/coverage.cpp
)
add_library(vantage::nbv_core ALIAS nbv_core)
target_include_directories(nbv_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/core/include)
target_link_libraries(nbv_core
  PUBLIC vantage::core vantage::geometry vantage::sensor_model vantage::map Eigen3::Eigen
  PRIVATE nanoflann::nanoflann Threads::Threads vantage::warnings)
# The counting loops are written for the vectoriser; -O3 lets GCC 12 use it.
target_compile_options(nbv_core PRIVATE $<$<CONFIG:Release>:-O3>)
set_target_properties(nbv_core PROPERTIES POSITION_INDEPENDENT_CODE ON)

add_subdirectory(node)
