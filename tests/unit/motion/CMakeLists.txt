add_executable(test_motion_roadmap test_roadmap.cpp test_map_checker.cpp)
target_link_libraries(test_motion_roadmap PRIVATE vantage::motion_core GTest::gtest_main vantage::warnings)
gtest_discover_tests(test_motion_roadmap TEST_PREFIX "motion." PROPERTIES LABELS unit TIMEOUT 60)

# The planner against an analytic fake world (PlanningWorld) on a deterministic work clock.
add_executable(test_motion_planner_world test_planner_world.cpp)
target_link_libraries(test_motion_planner_world PRIVATE vantage::motion_core vantage::robot vantage::scene GTest::gtest_main
                      vantage::warnings)
gtest_discover_tests(test_motion_planner_world TEST_PREFIX "motion." PROPERTIES LABELS unit TIMEOUT 60)

# Planner tests in the default scenes: need the scanner and the simulated arm.
add_executable(test_motion_planner test_planner.cpp)
target_link_libraries(test_motion_planner PRIVATE vantage::motion_core vantage::sensor_sim_core
                      vantage::arm_sim_core vantage::robot vantage::scene vantage::map vantage::mapping_core GTest::gtest_main
                      vantage::warnings)
# The seeded queries take ~75 s of CPU (273-331 s at a load average of 14 on 2 cores, and under
# the full ctest -j2); the rest seconds.
gtest_discover_tests(test_motion_planner TEST_PREFIX "motion." PROPERTIES LABELS unit TIMEOUT 500)
add_executable(test_motion_exploration test_exploration.cpp)
target_link_libraries(test_motion_exploration PRIVATE vantage::motion_core vantage::sensor_sim_core
                      vantage::arm_sim_core vantage::robot vantage::scene vantage::map vantage::mapping_core GTest::gtest_main
                      vantage::warnings)
# On the work clock each case does a fixed amount of work: the chair's 47 scans 43 s of CPU (143-259 s
# on the wall clock at load averages of 20-30 on 2 cores), each bunny case 25-32 s there.
gtest_discover_tests(test_motion_exploration TEST_PREFIX "motion." TEST_FILTER "-*Chair*" PROPERTIES LABELS unit
                     TIMEOUT 120)
gtest_discover_tests(test_motion_exploration TEST_PREFIX "motion." TEST_FILTER "*Chair*" PROPERTIES LABELS unit
                     TIMEOUT 300)
add_executable(test_motion_determinism test_determinism.cpp)
target_link_libraries(test_motion_determinism PRIVATE vantage::motion_core vantage::sensor_sim_core
                      vantage::arm_sim_core vantage::robot vantage::scene vantage::map vantage::mapping_core GTest::gtest_main
                      vantage::warnings)
gtest_discover_tests(test_motion_determinism TEST_PREFIX "motion." PROPERTIES LABELS unit TIMEOUT 120)
