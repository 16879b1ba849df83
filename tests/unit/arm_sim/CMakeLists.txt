add_executable(test_arm_sim test_arm_sim.cpp)
target_link_libraries(test_arm_sim PRIVATE vantage::arm_sim_core GTest::gtest_main vantage::warnings)
gtest_discover_tests(test_arm_sim PROPERTIES LABELS unit TIMEOUT 120)
