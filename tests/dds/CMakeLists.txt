# DDS tests: real participants, in one process or several (dds_peer is the second process), each
# on a domain id unique to its process, with bounded waits. Label dds.
# Fast DDS 2.9.1 itself deletes its liveliness readers through a pointer of another size (in
# RTPSReader's destructor, not in our code): under VANTAGE_SANITIZE that ASan check would abort
# every test at participant deletion, so it is switched off for these tests (leaks and the rest stay).
set(VANTAGE_DDS_TEST_ENV "")
if(VANTAGE_SANITIZE)
  set(VANTAGE_DDS_TEST_ENV ENVIRONMENT "ASAN_OPTIONS=new_delete_type_mismatch=0")
endif()

add_library(vantage_dds_testing STATIC support/child_process.cpp)
target_include_directories(vantage_dds_testing PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(vantage_dds_testing PUBLIC vantage::dds PRIVATE vantage::warnings)

add_executable(dds_peer dds_peer.cpp)
target_link_libraries(dds_peer PRIVATE vantage_dds_testing vantage::dds CLI11::CLI11 vantage::warnings)

add_executable(dds_convert_test convert_test.cpp)
target_link_libraries(dds_convert_test PRIVATE vantage_dds_testing vantage::dds GTest::gtest_main vantage::warnings)
gtest_discover_tests(dds_convert_test PROPERTIES LABELS dds TIMEOUT 30 ${VANTAGE_DDS_TEST_ENV})

add_executable(dds_runtime_test runtime_test.cpp)
target_link_libraries(dds_runtime_test PRIVATE vantage_dds_testing vantage::dds GTest::gtest_main vantage::warnings)
gtest_discover_tests(dds_runtime_test PROPERTIES LABELS dds TIMEOUT 60 ${VANTAGE_DDS_TEST_ENV})

add_executable(dds_two_process_test two_process_test.cpp)
target_link_libraries(dds_two_process_test PRIVATE vantage_dds_testing vantage::dds GTest::gtest_main vantage::warnings)
target_compile_definitions(dds_two_process_test PRIVATE VANTAGE_DDS_PEER="$<TARGET_FILE:dds_peer>")
add_dependencies(dds_two_process_test dds_peer)
gtest_discover_tests(dds_two_process_test PROPERTIES LABELS dds TIMEOUT 90 ${VANTAGE_DDS_TEST_ENV})

# vantage_monitor, the process, reading a coordinator's heartbeat (the run's progress).
add_executable(dds_monitor_test monitor_test.cpp)
target_link_libraries(dds_monitor_test PRIVATE vantage::dds coordinator_core GTest::gtest_main fmt::fmt vantage::warnings)
target_compile_definitions(dds_monitor_test PRIVATE VANTAGE_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}")
add_dependencies(dds_monitor_test vantage_monitor)
gtest_discover_tests(dds_monitor_test PROPERTIES LABELS dds TIMEOUT 60 ${VANTAGE_DDS_TEST_ENV})
