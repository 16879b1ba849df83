# System tests: the real executables, started by the real launcher, on a private DDS domain.
add_executable(system_test system_test.cpp)
target_link_libraries(system_test PRIVATE vantage_test_wait vantage::mcap nlohmann_json::nlohmann_json GTest::gtest_main vantage::warnings)
# The run's recording is also read by the MCAP reference reader (node, tests/mcap_reference).
target_compile_definitions(system_test PRIVATE VANTAGE_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}"
                                               VANTAGE_TEST_TMP="${CMAKE_CURRENT_BINARY_DIR}"
                                               VANTAGE_NODE="${VANTAGE_NODE_EXECUTABLE}"
                                               VANTAGE_MCAP_REFERENCE_DIR="${VANTAGE_SOURCE_DIR}/tests/mcap_reference")
add_dependencies(system_test vantage_launch vantage_coordinator vantage_report vantage_record vantage_scip vantage_scip_emulator)
gtest_discover_tests(system_test PROPERTIES LABELS system TIMEOUT 600 RUN_SERIAL TRUE)

# The front door: bad inputs refused before anything starts, and the launcher's run-time guards.
# Short processes on their own temp folders and domains: not serial.
add_executable(front_door_test front_door_test.cpp)
target_link_libraries(front_door_test PRIVATE vantage_test_wait vantage::robot vantage::scene vantage::kinematics vantage::dds coordinator_core
                      GTest::gtest_main fmt::fmt vantage::warnings)
target_compile_definitions(front_door_test PRIVATE VANTAGE_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}"
                                                   VANTAGE_TEST_TMP="${CMAKE_CURRENT_BINARY_DIR}"
                                                   VANTAGE_SOURCE_DIR="${VANTAGE_SOURCE_DIR}")
add_dependencies(front_door_test vantage_launch vantage_report vantage_arm_sim vantage_sensor_sim vantage_mapping
                 vantage_registration vantage_nbv vantage_motion vantage_coordinator vantage_record)
gtest_discover_tests(front_door_test PROPERTIES LABELS system TIMEOUT 300)

# What the deploy scripts print (deploy/steps.sh): one line per step, logs, failures.
add_test(NAME deploy_steps_test COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/deploy_steps_test.sh ${VANTAGE_SOURCE_DIR})
set_tests_properties(deploy_steps_test PROPERTIES LABELS unit TIMEOUT 60)
