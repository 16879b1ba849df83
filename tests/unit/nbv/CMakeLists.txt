add_executable(nbv_core_test
  search_test.cpp
  targets_test.cpp
  planner_test.cpp
  coverage_test.cpp
)
target_link_libraries(nbv_core_test PRIVATE vantage::nbv_core GTest::gtest_main vantage::warnings)
target_compile_definitions(nbv_core_test PRIVATE VANTAGE_SOURCE_DIR="${VANTAGE_SOURCE_DIR}")
gtest_discover_tests(nbv_core_test PROPERTIES LABELS unit TIMEOUT 120)

# The node over real DDS participants in one process (label dds), only when the node is built.
add_executable(nbv_node_dds_test node_dds_test.cpp)
target_link_libraries(nbv_node_dds_test PRIVATE nbv_node_lib vantage_test_wait GTest::gtest_main vantage::warnings)
target_compile_definitions(nbv_node_dds_test PRIVATE VANTAGE_SOURCE_DIR="${VANTAGE_SOURCE_DIR}")
gtest_discover_tests(nbv_node_dds_test PROPERTIES LABELS dds TIMEOUT 120 DISCOVERY_TIMEOUT 60)
