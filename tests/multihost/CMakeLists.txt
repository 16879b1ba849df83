# Several hosts on one machine: network namespaces joined by a user-space link (link_emulator:
# delay, loss, partitions; this kernel has no netem) that also counts the traffic by DDS topic.
# Needs root; without it the tests are skipped with a message (exit 77).
add_library(vantage_rtps_meter STATIC rtps_meter.cpp)
target_include_directories(vantage_rtps_meter PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(vantage_rtps_meter PRIVATE fmt::fmt vantage::warnings)
add_executable(link_emulator link_emulator.cpp)
target_link_libraries(link_emulator PRIVATE vantage_rtps_meter CLI11::CLI11 fmt::fmt vantage::warnings)
# The meter on packets built in the test: no root, no namespaces.
add_executable(rtps_meter_test rtps_meter_test.cpp)
target_link_libraries(rtps_meter_test PRIVATE vantage_rtps_meter GTest::gtest_main vantage::warnings)
gtest_discover_tests(rtps_meter_test TEST_PREFIX "multihost." PROPERTIES LABELS unit TIMEOUT 60)

find_program(VANTAGE_PYTHON3 NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(NOT VANTAGE_PYTHON3)
  find_program(VANTAGE_PYTHON3 NAMES python3 REQUIRED)
endif()
set(multihost_script ${CMAKE_CURRENT_SOURCE_DIR}/multihost_test.py)
set(multihost_args --bin ${CMAKE_RUNTIME_OUTPUT_DIRECTORY} --source ${VANTAGE_SOURCE_DIR}
                   --work ${CMAKE_CURRENT_BINARY_DIR}/work)
add_test(NAME multihost_two_hosts COMMAND ${VANTAGE_PYTHON3} ${multihost_script} ${multihost_args}
                                          --name clean --max-views 12)
add_test(NAME multihost_link_faults COMMAND ${VANTAGE_PYTHON3} ${multihost_script} ${multihost_args}
                                            --name faults --max-views 12 --delay-ms 50 --loss 0.01 --partition-at 5)
# DDS Security on both hosts (docs/security.md, "Several hosts"): discovery by unicast to the plan's
# addresses, and nothing in clear on the link. (A name with "Secur": ctest -R Secur runs it too.)
add_test(NAME SecureRun.AcrossTwoHostsNothingInClearOnTheLink
         COMMAND ${VANTAGE_PYTHON3} ${multihost_script} ${multihost_args} --name secure --secure --max-views 3)
# deploy/README.md's walk-through, followed as written (by hand, then as systemd units).
add_test(NAME multihost_walkthrough COMMAND ${VANTAGE_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/walkthrough_test.py
                                            ${multihost_args})
set_tests_properties(multihost_two_hosts multihost_link_faults multihost_walkthrough
                     SecureRun.AcrossTwoHostsNothingInClearOnTheLink PROPERTIES LABELS multihost
                     TIMEOUT 600 RUN_SERIAL TRUE SKIP_RETURN_CODE 77)
