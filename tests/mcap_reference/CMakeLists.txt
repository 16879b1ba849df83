# The reference-reader check (label unit): C++ writes a recording of every message type, node reads
# it with @mcap/core and decodes it with Foxglove's OMG IDL reader (check.mjs). The node packages
# are installed into node_modules/ here by deploy/install_deps.sh (npm ci, package-lock.json).
vantage_require_npm(${CMAKE_CURRENT_SOURCE_DIR} @mcap/core @mcap/support @foxglove/omgidl-parser
                    @foxglove/omgidl-serialization @foxglove/schemas)
add_executable(mcap_reference_test reference_test.cpp)
target_link_libraries(mcap_reference_test PRIVATE vantage_test_wait vantage::mcap vantage::idl_schemas vantage::msg_json vantage::map
  GTest::gtest_main vantage::warnings)
target_compile_definitions(mcap_reference_test PRIVATE
  VANTAGE_NODE="${VANTAGE_NODE_EXECUTABLE}"
  VANTAGE_MCAP_REFERENCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}"
  VANTAGE_TEST_OUTPUT_DIR="${CMAKE_CURRENT_BINARY_DIR}/out")
gtest_discover_tests(mcap_reference_test PROPERTIES LABELS "unit;reference" TIMEOUT 120 DISCOVERY_TIMEOUT 60)

# vantage_mcap, the CLI, on good and bad files (label system: it runs the executable).
add_executable(mcap_cli_test cli_test.cpp)
target_link_libraries(mcap_cli_test PRIVATE vantage::mcap vantage::idl_schemas vantage::msg_json vantage::map
  GTest::gtest_main vantage::warnings)
target_compile_definitions(mcap_cli_test PRIVATE
  VANTAGE_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}"
  VANTAGE_TEST_OUTPUT_DIR="${CMAKE_CURRENT_BINARY_DIR}/out")
add_dependencies(mcap_cli_test vantage_mcap_cli)
gtest_discover_tests(mcap_cli_test PROPERTIES LABELS system TIMEOUT 120 DISCOVERY_TIMEOUT 60)

# Foxglove's 3D channels (vantage::foxglove): converted from a raw recording, decoded by Foxglove's
# readers (foxglove_check.mjs) and compared with forward kinematics, point counts and the map.
add_executable(mcap_foxglove_test foxglove_test.cpp)
target_link_libraries(mcap_foxglove_test PRIVATE vantage_test_wait vantage::foxglove vantage::mcap vantage::idl_schemas vantage::msg_json
  vantage::dds vantage::map vantage::kinematics vantage::robot vantage::scene vantage::sensor_model
  GTest::gtest_main vantage::warnings)
target_compile_definitions(mcap_foxglove_test PRIVATE
  VANTAGE_NODE="${VANTAGE_NODE_EXECUTABLE}"
  VANTAGE_MCAP_REFERENCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}"
  VANTAGE_FOXGLOVE_IDL_DIR="${PROJECT_SOURCE_DIR}/idl/foxglove"
  VANTAGE_SCENE_FILE="${PROJECT_SOURCE_DIR}/config/scenes/bunny.yaml"
  VANTAGE_TEST_OUTPUT_DIR="${CMAKE_CURRENT_BINARY_DIR}/out")
gtest_discover_tests(mcap_foxglove_test PROPERTIES LABELS "unit;reference" TIMEOUT 120 DISCOVERY_TIMEOUT 60)
