# Registration core tests: the sensor engineer's simulated scanner and the bunny supply the scans.
add_library(registration_test_support STATIC bunny_fixture.cpp)
target_include_directories(registration_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(registration_test_support PRIVATE VANTAGE_SOURCE_DIR="${VANTAGE_SOURCE_DIR}")
target_link_libraries(registration_test_support
  PUBLIC registration_core sensor_sim_core vantage::scene
  PRIVATE vantage::warnings)

add_executable(registration_unit_tests
  bunny_run_test.cpp
  icp_test.cpp
  checks_test.cpp
  output_test.cpp
  scene_run_test.cpp)
target_link_libraries(registration_unit_tests PRIVATE registration_test_support evaluator_core arm_sim_core
                      vantage::robot GTest::gtest_main vantage::warnings)
gtest_discover_tests(registration_unit_tests PROPERTIES LABELS unit TIMEOUT 180 ENVIRONMENT OMP_WAIT_POLICY=passive)

# The node between real participants: label dds (needs the DDS runtime and the messages).
add_executable(registration_node_dds_tests node_dds_test.cpp)
target_link_libraries(registration_node_dds_tests PRIVATE registration_node_lib registration_test_support
                      GTest::gtest_main vantage::warnings)
gtest_discover_tests(registration_node_dds_tests PROPERTIES LABELS dds TIMEOUT 120 ENVIRONMENT OMP_WAIT_POLICY=passive)
