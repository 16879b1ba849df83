# DDS tests: real participants, in one process or several (dds_peer is the second process), each
# on a domain id unique to its process, with bounded waits. Label dds.
add_library(vantage_dds_testing STATIC support/child_process.cpp)
target_include_directories(vantage_dds_testing PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(vantage_dds_testing PUBLIC vantage::dds PRIVATE vantage::warnings)

add_executable(dds_peer dds_peer.cpp)
target_link_libraries(dds_peer PRIVATE vantage_dds_testing vantage::dds CLI11::CLI11 vantage::warnings)

add_executable(dds_convert_test convert_test.cpp)
target_link_libraries(dds_convert_test PRIVATE vantage_dds_testing vantage::dds GTest::gtest_main vantage::warnings)
gtest_discover_tests(dds_convert_test PROPERTIES LABELS dds TIMEOUT 30)

add_executable(dds_runtime_test runtime_test.cpp)
target_link_libraries(dds_runtime_test PRIVATE vantage_dds_testing vantage::dds GTest::gtest_main vantage::warnings)
gtest_discover_tests(dds_runtime_test PROPERTIES LABELS dds TIMEOUT 60)

add_executable(dds_two_process_test two_process_test.cpp)
target_link_libraries(dds_two_process_test PRIVATE vantage_dds_testing vantage::dds GTest::gtest_main vantage::warnings)
target_compile_definitions(dds_two_process_test PRIVATE VANTAGE_DDS_PEER="$<TARGET_FILE:dds_peer>")
add_dependencies(dds_two_process_test dds_peer)
gtest_discover_tests(dds_two_process_test PROPERTIES LABELS dds TIMEOUT 90)
