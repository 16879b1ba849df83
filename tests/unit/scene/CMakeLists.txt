add_executable(scene_test scene_test.cpp)
target_link_libraries(scene_test PRIVATE vantage::scene GTest::gtest_main vantage::warnings)
target_compile_definitions(scene_test PRIVATE VANTAGE_SOURCE_DIR="${VANTAGE_SOURCE_DIR}")
gtest_discover_tests(scene_test PROPERTIES LABELS unit TIMEOUT 60)
