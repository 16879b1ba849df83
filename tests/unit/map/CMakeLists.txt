add_executable(map_unit_tests
  map_delta_test.cpp
  occupancy_map_test.cpp
  integrator_test.cpp
  replica_test.cpp
  octomap_io_test.cpp)
target_include_directories(map_unit_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(map_unit_tests PRIVATE vantage::map vantage::octomap GTest::gtest_main vantage::warnings)
gtest_discover_tests(map_unit_tests PROPERTIES LABELS unit TIMEOUT 120 DISCOVERY_TIMEOUT 60)
