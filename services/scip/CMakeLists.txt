# The hardware sensor: Hokuyo's SCIP 2.0 protocol and the driver's logic (core, no DDS), the
# device emulator (simulation side, emulator/) and the driver process (node/).
add_library(scip_core
  core/src/protocol.cpp
  core/src/link.cpp
  core/src/clock.cpp
  core/src/driver.cpp
  core/src/sweep.cpp
)
add_library(vantage::scip_core ALIAS scip_core)
target_include_directories(scip_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/core/include)
target_link_libraries(scip_core PUBLIC vantage::core vantage::sensor_model vantage::kinematics PRIVATE vantage::warnings)
set_target_properties(scip_core PROPERTIES POSITION_INDEPENDENT_CODE ON)

# The device emulator's SCIP side (no scene): the state machine, faults, TCP and pty servers.
add_library(scip_emulator_core emulator/src/emulator.cpp)
add_library(vantage::scip_emulator_core ALIAS scip_emulator_core)
target_include_directories(scip_emulator_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/emulator/include)
target_link_libraries(scip_emulator_core PUBLIC scip_core PRIVATE vantage::warnings)

# vantage_scip_emulator: the device over loopback TCP or a pty, its lines cast in the scene at the
# arm's true joints (arm_sim's truth topic) or at fixed joints.
add_executable(vantage_scip_emulator emulator/main.cpp emulator/service.cpp emulator/scene_line_source.cpp)
target_include_directories(vantage_scip_emulator PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/emulator)
target_link_libraries(vantage_scip_emulator PRIVATE scip_emulator_core sensor_sim_core vantage::node vantage::robot vantage::scene vantage::dds
                      vantage::idl vantage::logging CLI11::CLI11 fmt::fmt vantage::warnings)

# vantage_scip: the driver process behind the sensor topics.
add_library(scip_node STATIC node/scip_node.cpp)
target_include_directories(scip_node PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/node)
target_link_libraries(scip_node PUBLIC scip_core vantage::dds vantage::idl PRIVATE vantage::logging fmt::fmt vantage::warnings)
add_executable(vantage_scip node/main.cpp node/service.cpp)
target_link_libraries(vantage_scip PRIVATE scip_node vantage::node vantage::robot vantage::scene vantage::logging CLI11::CLI11 fmt::fmt
                      vantage::warnings)
