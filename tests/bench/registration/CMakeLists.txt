add_executable(registration_bench registration_bench.cpp)
target_link_libraries(registration_bench PRIVATE registration_test_support vantage::warnings)
# Short version: three scans, no GICP; checks accuracy, never time. Passive OpenMP waiting: on a
# shared, oversubscribed machine spinning threads only steal the cores the other thread needs.
add_test(NAME registration_bench_short COMMAND registration_bench --scans 3 --no-gicp --check)
set_tests_properties(registration_bench_short PROPERTIES LABELS bench TIMEOUT 240 ENVIRONMENT OMP_WAIT_POLICY=passive)
