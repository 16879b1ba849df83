# PCL is used only in src/pcl_surface.cpp and src/pcl_reference.cpp; public headers are Eigen-only.
find_package(PCL 1.13 REQUIRED COMPONENTS common kdtree search features registration surface io)
find_package(nanoflann REQUIRED)
find_package(OpenMP REQUIRED COMPONENTS CXX)

add_library(registration_core
  src/object_model.cpp
  src/icp.cpp
  src/registrar.cpp
  src/mesh_io.cpp
  src/pcl_surface.cpp
  src/pcl_reference.cpp)
add_library(vantage::registration_core ALIAS registration_core)
target_include_directories(registration_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(registration_core
  PUBLIC vantage::core vantage::geometry vantage::sensor_model vantage::kinematics Eigen3::Eigen
  PRIVATE nanoflann::nanoflann OpenMP::OpenMP_CXX fmt::fmt vantage::warnings)
set_target_properties(registration_core PROPERTIES POSITION_INDEPENDENT_CODE ON)

# PCL's headers (as system headers: they are not warning-clean) and definitions only where PCL is used.
set(_pcl_sources src/pcl_surface.cpp src/pcl_reference.cpp)
set(_pcl_flags ${PCL_DEFINITIONS})
foreach(dir ${PCL_INCLUDE_DIRS})
  if(NOT dir STREQUAL "/usr/include")  # -isystem /usr/include breaks #include_next in libstdc++
    list(APPEND _pcl_flags -isystem ${dir})
  endif()
endforeach()
set_source_files_properties(${_pcl_sources} PROPERTIES COMPILE_OPTIONS "${_pcl_flags}")
# The PCL libraries themselves, not PCL_LIBRARIES (which drags in VTK, Qt and OpenNI).
target_link_libraries(registration_core PRIVATE pcl_common pcl_kdtree pcl_search pcl_features pcl_registration pcl_surface pcl_io)
# GCC 12 reports a false -Warray-bounds inside Eigen's SSE loads as PCL's SVD estimator instantiates them.
set_property(SOURCE src/pcl_reference.cpp APPEND PROPERTY COMPILE_OPTIONS -Wno-array-bounds)
