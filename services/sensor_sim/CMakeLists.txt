# The simulated range scanner: a pure core (Embree ray casting, URG-04LX range model) and the node.
add_library(sensor_sim_core
  core/src/ray_caster.cpp
  core/src/scanner.cpp
  core/src/simulated_sensor.cpp
  core/src/scan_io.cpp
)
add_library(vantage::sensor_sim_core ALIAS sensor_sim_core)
target_include_directories(sensor_sim_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/core/include)
# Embree is PRIVATE: no Embree type appears in the public headers.
target_link_libraries(sensor_sim_core
  PUBLIC vantage::core vantage::geometry vantage::sensor_model vantage::scene vantage::kinematics
  PRIVATE embree nlohmann_json::nlohmann_json vantage::warnings)
set_target_properties(sensor_sim_core PROPERTIES POSITION_INDEPENDENT_CODE ON)

add_subdirectory(node)
