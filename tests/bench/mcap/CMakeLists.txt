add_executable(mcap_bench mcap_bench.cpp)
target_link_libraries(mcap_bench PRIVATE vantage::mcap vantage::warnings)
# Short version under ctest: checks every message is read back, never the times.
add_test(NAME mcap_bench_short COMMAND mcap_bench --messages 20 --check)
set_tests_properties(mcap_bench_short PROPERTIES LABELS bench TIMEOUT 120)
