# The DDS Security permission table and its documents (no Fast DDS): checked against topics.hpp
# and docs/architecture.md's topic table.
add_executable(security_policy_test security_policy_test.cpp)
target_link_libraries(security_policy_test PRIVATE vantage::dds_security GTest::gtest_main vantage::warnings)
target_compile_definitions(security_policy_test PRIVATE VANTAGE_ARCHITECTURE_MD="${VANTAGE_SOURCE_DIR}/docs/architecture.md")
gtest_discover_tests(security_policy_test PROPERTIES LABELS unit TIMEOUT 30)
