add_executable(nbv_core_test
  search_test.cpp
  targets_test.cpp
  planner_test.cpp
)
target_link_libraries(nbv_core_test PRIVATE vantage::nbv_core GTest::gtest_main vantage::warnings)
target_compile_definitions(nbv_core_test PRIVATE VANTAGE_SOURCE_DIR="${VANTAGE_SOURCE_DIR}")
gtest_discover_tests(nbv_core_test PROPERTIES LABELS unit TIMEOUT 120)
