if(NOT TARGET vantage::motion_core)
  return()
endif()

add_executable(test_motion_roadmap test_roadmap.cpp)
target_link_libraries(test_motion_roadmap PRIVATE vantage::motion_core GTest::gtest_main vantage::warnings)
gtest_discover_tests(test_motion_roadmap TEST_PREFIX "motion." PROPERTIES LABELS unit TIMEOUT 60)
