add_executable(scene_test scene_test.cpp cloud_io_test.cpp)
target_link_libraries(scene_test PRIVATE vantage::scene GTest::gtest_main vantage::warnings)
target_compile_definitions(scene_test PRIVATE VANTAGE_SOURCE_DIR="${VANTAGE_SOURCE_DIR}")
gtest_discover_tests(scene_test PROPERTIES LABELS unit TIMEOUT 60)

# The default scenes against the arm model and the simulator (needs vantage::robot).
add_executable(scene_robot_test scene_robot_test.cpp)
target_link_libraries(scene_robot_test PRIVATE vantage::robot vantage::sensor_sim_core vantage::evaluator_core
                      GTest::gtest_main vantage::warnings)
target_compile_definitions(scene_robot_test PRIVATE VANTAGE_SOURCE_DIR="${VANTAGE_SOURCE_DIR}")
gtest_discover_tests(scene_robot_test PROPERTIES LABELS unit TIMEOUT 120)
