# The recorder under a 100 Hz range-image stream plus map and model traffic (vantage_record as its
# own process). Under ctest (label bench) the short form: 1 s.
add_executable(recorder_bench recorder_bench.cpp)
target_link_libraries(recorder_bench PRIVATE vantage_dds_testing vantage::dds vantage::mcap CLI11::CLI11 vantage::warnings)
target_compile_definitions(recorder_bench PRIVATE VANTAGE_RECORD="$<TARGET_FILE:vantage_record>")
add_dependencies(recorder_bench vantage_record)
add_test(NAME recorder_bench COMMAND recorder_bench --seconds 1)
set_tests_properties(recorder_bench PROPERTIES LABELS bench TIMEOUT 120)
