add_executable(bench_nbv_search bench_nbv_search.cpp)
target_link_libraries(bench_nbv_search PRIVATE vantage::nbv_core vantage::map vantage::warnings)
add_test(NAME bench_nbv_search_short COMMAND bench_nbv_search --short)
set_tests_properties(bench_nbv_search_short PROPERTIES LABELS bench TIMEOUT 300)
