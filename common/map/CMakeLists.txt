# vantage::map: the three-state workspace map, its probabilistic primary, scan integration,
# versioned deltas and snapshots, replicas, and OctoMap file interoperability.
add_library(vantage_map
  src/map_delta.cpp
  src/occupancy_map.cpp
  src/probabilistic_map.cpp
  src/scan_integrator.cpp
  src/ray_batch.cpp
  src/map_replica.cpp
  src/octomap_io.cpp)
add_library(vantage::map ALIAS vantage_map)
target_include_directories(vantage_map PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(vantage_map
  PUBLIC vantage::core vantage::geometry vantage::sensor_model Eigen3::Eigen
  PRIVATE fmt::fmt vantage::octomap PkgConfig::ZSTD Threads::Threads vantage::warnings)
set_target_properties(vantage_map PROPERTIES POSITION_INDEPENDENT_CODE ON)
