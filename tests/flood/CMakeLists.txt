# Floods (label flood, docs/bounds.md): a test participant floods a real service process on a
# private domain (loopback); bounded counts and waits.
add_executable(flood_test flood_test.cpp)
target_link_libraries(flood_test PRIVATE vantage_dds_testing vantage::dds vantage::geometry GTest::gtest_main vantage::warnings)
target_compile_definitions(flood_test PRIVATE VANTAGE_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}")
add_dependencies(flood_test vantage_motion vantage_registration vantage_mapping)
gtest_discover_tests(flood_test PROPERTIES LABELS flood TIMEOUT 180)
