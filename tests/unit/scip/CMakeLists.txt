add_executable(scip_protocol_test protocol_test.cpp)
target_link_libraries(scip_protocol_test PRIVATE vantage::scip_core GTest::gtest_main vantage::warnings)
gtest_discover_tests(scip_protocol_test PROPERTIES LABELS unit TIMEOUT 60)

# The driver against the emulator over loopback TCP and a pty (real time: a few seconds each).
add_executable(scip_driver_test driver_test.cpp)
target_link_libraries(scip_driver_test PRIVATE vantage::scip_core vantage::scip_emulator_core GTest::gtest_main vantage::warnings)
gtest_discover_tests(scip_driver_test PROPERTIES LABELS unit TIMEOUT 120)

# The driver node over real DDS, against the emulator over loopback TCP (label dds).
add_executable(scip_node_test node_dds_test.cpp)
target_link_libraries(scip_node_test PRIVATE scip_node vantage::scip_emulator_core vantage::robot vantage::scene
                      GTest::gtest_main vantage::warnings)
target_compile_definitions(scip_node_test PRIVATE VANTAGE_SOURCE_DIR="${VANTAGE_SOURCE_DIR}")
gtest_discover_tests(scip_node_test PROPERTIES LABELS dds TIMEOUT 90)
