# The replayer's core (recording checks, pacing, scan matching) without DDS.
add_executable(replay_core_test replay_core_test.cpp)
target_link_libraries(replay_core_test PRIVATE replay_core vantage::mcap vantage::idl_schemas fmt::fmt GTest::gtest_main
                      vantage::warnings)
gtest_discover_tests(replay_core_test PROPERTIES LABELS unit TIMEOUT 60)
