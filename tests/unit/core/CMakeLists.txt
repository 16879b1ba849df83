add_executable(core_test work_clock_test.cpp files_test.cpp)
target_link_libraries(core_test PRIVATE vantage::core GTest::gtest_main Threads::Threads vantage::warnings)
gtest_discover_tests(core_test TEST_PREFIX "core." PROPERTIES LABELS unit TIMEOUT 60)
