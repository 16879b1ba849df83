add_executable(sensor_sim_test scanner_test.cpp)
target_link_libraries(sensor_sim_test PRIVATE vantage::sensor_sim_core vantage::scene GTest::gtest_main vantage::warnings)
gtest_discover_tests(sensor_sim_test PROPERTIES LABELS unit TIMEOUT 60)
