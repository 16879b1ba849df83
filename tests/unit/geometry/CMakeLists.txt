add_executable(geometry_test geometry_test.cpp)
target_link_libraries(geometry_test PRIVATE vantage::geometry GTest::gtest_main vantage::warnings)
gtest_discover_tests(geometry_test PROPERTIES LABELS unit TIMEOUT 60)
