add_executable(mapping_unit_tests mapping_core_test.cpp)
target_include_directories(mapping_unit_tests PRIVATE ${CMAKE_SOURCE_DIR}/tests/unit/map)
target_link_libraries(mapping_unit_tests PRIVATE mapping_core vantage::config GTest::gtest_main vantage::warnings)
gtest_discover_tests(mapping_unit_tests PROPERTIES LABELS unit TIMEOUT 120 DISCOVERY_TIMEOUT 60)

# The node over real DDS participants in one process (label dds), only when the node is built.
add_executable(mapping_node_dds_test node_dds_test.cpp)
target_include_directories(mapping_node_dds_test PRIVATE ${CMAKE_SOURCE_DIR}/tests/unit/map)
target_link_libraries(mapping_node_dds_test PRIVATE mapping_node_lib vantage::map GTest::gtest_main vantage::warnings)
gtest_discover_tests(mapping_node_dds_test PROPERTIES LABELS dds TIMEOUT 180 DISCOVERY_TIMEOUT 60)
