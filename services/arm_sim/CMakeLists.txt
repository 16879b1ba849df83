# The simulated arm: a pure core (trajectory execution, ground-truth collision checks, encoder
# model) and the DDS node.
add_library(arm_sim_core
  core/src/world_collision.cpp
  core/src/arm_simulator.cpp)
add_library(vantage::arm_sim_core ALIAS arm_sim_core)
target_include_directories(arm_sim_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/core/include)
# FCL is PRIVATE: no FCL type appears in the public headers.
target_link_libraries(arm_sim_core
  PUBLIC vantage::core vantage::geometry vantage::kinematics
  PRIVATE fcl fmt::fmt vantage::warnings)
set_target_properties(arm_sim_core PROPERTIES POSITION_INDEPENDENT_CODE ON)

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/node/CMakeLists.txt)
  add_subdirectory(node)
endif()
