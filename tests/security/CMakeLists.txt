# DDS Security (docs/security.md): ctest names Security.* (label dds: participants and single
# service processes) and SecureRun.* (label system: vantage_launch --secure). Every test makes
# its own CA and identities in a temp folder with deploy/security/make_identities.sh (openssl).
add_executable(security_test security_test.cpp)
target_link_libraries(security_test PRIVATE vantage_dds_testing vantage::dds vantage::dds_security GTest::gtest_main
                      vantage::warnings)
target_compile_definitions(security_test PRIVATE VANTAGE_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}"
                                                 VANTAGE_TEST_TMP="${CMAKE_CURRENT_BINARY_DIR}"
                                                 VANTAGE_SOURCE_DIR="${VANTAGE_SOURCE_DIR}")
add_dependencies(security_test vantage_security_policy vantage_arm_sim vantage_sensor_sim)
gtest_discover_tests(security_test PROPERTIES LABELS dds TIMEOUT 120)

add_executable(secure_run_test secure_run_test.cpp)
target_link_libraries(secure_run_test PRIVATE vantage_test_wait vantage::dds vantage::mcap nlohmann_json::nlohmann_json GTest::gtest_main
                      vantage::warnings)
target_compile_definitions(secure_run_test PRIVATE VANTAGE_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}"
                                                   VANTAGE_TEST_TMP="${CMAKE_CURRENT_BINARY_DIR}")
add_dependencies(secure_run_test vantage_launch vantage_coordinator vantage_report vantage_record vantage_security_policy)
gtest_discover_tests(secure_run_test PROPERTIES LABELS system TIMEOUT 600 RUN_SERIAL TRUE)
