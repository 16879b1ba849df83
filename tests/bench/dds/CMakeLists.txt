# One-way latency of a 256x256 range image between two processes (ping-pong, RTT/2), per
# participant profile, plain and secured (DDS Security), and the throughput of range images one way.
# Under ctest (label bench) it runs the short form: 200 samples and 50 streamed images per row.
add_executable(dds_latency_bench latency_bench.cpp)
target_link_libraries(dds_latency_bench PRIVATE vantage_dds_testing vantage::dds CLI11::CLI11 vantage::warnings)
target_compile_definitions(dds_latency_bench PRIVATE VANTAGE_DDS_PEER="$<TARGET_FILE:dds_peer>"
                          VANTAGE_SOURCE_DIR="${VANTAGE_SOURCE_DIR}" VANTAGE_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}")
add_dependencies(dds_latency_bench dds_peer vantage_security_policy)
# Plain and secured rows (DDS Security) side by side; the secured ones are the ctest name's "Secur".
add_test(NAME dds_latency_bench COMMAND dds_latency_bench --samples 200 --stream 50)
set_tests_properties(dds_latency_bench PROPERTIES LABELS bench TIMEOUT 300)
if(VANTAGE_SANITIZE)  # see tests/dds/CMakeLists.txt
  set_tests_properties(dds_latency_bench PROPERTIES ENVIRONMENT "ASAN_OPTIONS=new_delete_type_mismatch=0")
endif()
