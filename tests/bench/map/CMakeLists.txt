add_executable(map_bench map_bench.cpp)
target_include_directories(map_bench PRIVATE ${CMAKE_SOURCE_DIR}/tests/unit/map)
target_link_libraries(map_bench PRIVATE vantage::map vantage::octomap vantage::warnings)
# Short version under ctest: checks the agreement figures, never the times.
add_test(NAME map_bench_short COMMAND map_bench --scans 3 --octomap-scans 1 --check)
set_tests_properties(map_bench_short PROPERTIES LABELS bench TIMEOUT 120)

add_executable(octomap_export_bench octomap_export_bench.cpp)
target_include_directories(octomap_export_bench PRIVATE ${CMAKE_SOURCE_DIR}/tests/unit/map)
target_link_libraries(octomap_export_bench PRIVATE vantage::map vantage::octomap vantage::warnings)
# Short version under ctest: both writers on a 64^3 grid must give the same files; times are printed only.
add_test(NAME octomap_export_bench_short COMMAND octomap_export_bench --dims 64 --check)
set_tests_properties(octomap_export_bench_short PROPERTIES LABELS bench TIMEOUT 120)
