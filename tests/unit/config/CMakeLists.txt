add_executable(config_test config_test.cpp)
target_link_libraries(config_test PRIVATE vantage::config GTest::gtest_main vantage::warnings)
gtest_discover_tests(config_test PROPERTIES LABELS unit TIMEOUT 60)
