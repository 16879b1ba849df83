add_executable(mcap_unit_tests mcap_test.cpp idl_schemas_test.cpp)
target_include_directories(mcap_unit_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(mcap_unit_tests PRIVATE vantage::mcap vantage::idl_schemas GTest::gtest_main vantage::warnings)
gtest_discover_tests(mcap_unit_tests PROPERTIES LABELS unit TIMEOUT 120 DISCOVERY_TIMEOUT 60)
