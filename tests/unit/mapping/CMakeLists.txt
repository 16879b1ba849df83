add_executable(mapping_unit_tests mapping_core_test.cpp)
target_include_directories(mapping_unit_tests PRIVATE ${CMAKE_SOURCE_DIR}/tests/unit/map)
target_link_libraries(mapping_unit_tests PRIVATE mapping_core vantage::config GTest::gtest_main vantage::warnings)
gtest_discover_tests(mapping_unit_tests PROPERTIES LABELS unit TIMEOUT 120 DISCOVERY_TIMEOUT 60)
