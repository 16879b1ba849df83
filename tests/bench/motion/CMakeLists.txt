add_executable(bench_motion bench_motion.cpp)
target_link_libraries(bench_motion PRIVATE vantage::motion_core vantage::mapping_core vantage::sensor_sim_core vantage::arm_sim_core
                      vantage::robot vantage::scene vantage::map vantage::warnings)
add_test(NAME motion.bench COMMAND bench_motion --short)
set_tests_properties(motion.bench PROPERTIES LABELS bench TIMEOUT 600)
