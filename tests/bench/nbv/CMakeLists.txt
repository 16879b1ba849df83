add_executable(bench_nbv_search bench_nbv_search.cpp)
target_link_libraries(bench_nbv_search PRIVATE vantage::nbv_core vantage::map vantage::warnings)
add_test(NAME bench_nbv_search_short COMMAND bench_nbv_search --short)
set_tests_properties(bench_nbv_search_short PROPERTIES LABELS bench TIMEOUT 300)

# On realistic input: the bunny scene scanned by sensor_sim and integrated by the mapping library.
add_executable(bench_nbv_scene bench_nbv_scene.cpp)
target_link_libraries(bench_nbv_scene PRIVATE vantage::nbv_core vantage::map vantage::scene sensor_sim_core vantage::warnings)
add_test(NAME bench_nbv_scene_short COMMAND bench_nbv_scene --views 2 --subset 3000)
set_tests_properties(bench_nbv_scene_short PROPERTIES LABELS bench TIMEOUT 300)
