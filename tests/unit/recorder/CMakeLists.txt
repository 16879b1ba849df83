# The recorder's core (MCAP recording, queue) without DDS.
add_executable(recorder_core_test recorder_core_test.cpp)
target_link_libraries(recorder_core_test PRIVATE recorder_core vantage::mcap vantage::idl_schemas GTest::gtest_main
                      vantage::warnings)
gtest_discover_tests(recorder_core_test PROPERTIES LABELS unit TIMEOUT 60)

# The node over real DDS in one process, and vantage_record as a process (label dds).
add_executable(recorder_dds_test recorder_dds_test.cpp)
target_link_libraries(recorder_dds_test PRIVATE recorder_node vantage_dds_testing vantage::mcap GTest::gtest_main
                      vantage::warnings)
gtest_discover_tests(recorder_dds_test PROPERTIES LABELS dds TIMEOUT 90)

add_executable(recorder_process_test recorder_process_test.cpp)
target_link_libraries(recorder_process_test PRIVATE vantage_dds_testing vantage::dds vantage::mcap GTest::gtest_main
                      vantage::warnings)
target_compile_definitions(recorder_process_test PRIVATE VANTAGE_RECORD="$<TARGET_FILE:vantage_record>")
add_dependencies(recorder_process_test vantage_record)
gtest_discover_tests(recorder_process_test PROPERTIES LABELS dds TIMEOUT 120)
