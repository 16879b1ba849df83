add_executable(sensor_sim_test scanner_test.cpp)
target_link_libraries(sensor_sim_test PRIVATE vantage::sensor_sim_core vantage::scene GTest::gtest_main vantage::warnings)
gtest_discover_tests(sensor_sim_test PROPERTIES LABELS unit TIMEOUT 60)

# The node over real DDS in one process (label dds; needs the DDS runtime and the robot library).
add_executable(sensor_sim_node_test node_dds_test.cpp)
target_link_libraries(sensor_sim_node_test PRIVATE sensor_sim_node vantage::robot vantage::scene vantage_test_wait GTest::gtest_main
                      vantage::warnings)
target_compile_definitions(sensor_sim_node_test PRIVATE VANTAGE_SOURCE_DIR="${VANTAGE_SOURCE_DIR}")
gtest_discover_tests(sensor_sim_node_test PROPERTIES LABELS dds TIMEOUT 90)
