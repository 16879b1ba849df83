add_executable(sensor_model_test sensor_model_test.cpp)
target_link_libraries(sensor_model_test PRIVATE vantage::sensor_model GTest::gtest_main vantage::warnings)
gtest_discover_tests(sensor_model_test PROPERTIES LABELS unit TIMEOUT 60)
