add_executable(coordinator_test coordinator_test.cpp report_test.cpp report_view_test.cpp)
target_link_libraries(coordinator_test PRIVATE vantage::coordinator_core nlohmann_json::nlohmann_json GTest::gtest_main vantage::warnings)
target_compile_definitions(coordinator_test PRIVATE VANTAGE_TEST_TMP="${CMAKE_CURRENT_BINARY_DIR}")
gtest_discover_tests(coordinator_test PROPERTIES LABELS unit TIMEOUT 60)
