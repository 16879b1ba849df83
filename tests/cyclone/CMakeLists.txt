# The Cyclone DDS cross-check (label dds): a C reader built against Cyclone DDS with types that
# Cyclone's idlc generates from idl/, fed by this build's Fast DDS writers (tests/cyclone/README.md).
# Required, like every dependency: Debian's cyclonedds-dev (libddsc) and cyclonedds-tools (idlc),
# installed by deploy/install_deps.sh; without either the configure stops naming it.
find_package(CycloneDDS QUIET CONFIG)
if(NOT CycloneDDS_FOUND)
  message(FATAL_ERROR "tests/cyclone: Cyclone DDS (Debian's cyclonedds-dev) not found; deploy/install_deps.sh installs it")
endif()
find_program(VANTAGE_IDLC idlc)
if(NOT VANTAGE_IDLC)
  message(FATAL_ERROR "tests/cyclone: Cyclone's idlc (Debian's cyclonedds-tools) not found; deploy/install_deps.sh installs it")
endif()

# idlc over every IDL file, into the build folder (nothing generated is committed).
set(cyclone_out ${CMAKE_CURRENT_BINARY_DIR}/generated)
file(MAKE_DIRECTORY ${cyclone_out})
set(cyclone_sources "")
get_property(idl_files GLOBAL PROPERTY VANTAGE_IDL_FILES)
foreach(idl ${idl_files})
  get_filename_component(stem ${idl} NAME_WE)
  add_custom_command(
    OUTPUT ${cyclone_out}/${stem}.c ${cyclone_out}/${stem}.h
    COMMAND ${VANTAGE_IDLC} -I ${PROJECT_SOURCE_DIR}/idl -o ${cyclone_out} ${PROJECT_SOURCE_DIR}/idl/${idl}
    DEPENDS ${PROJECT_SOURCE_DIR}/idl/${idl}
    COMMENT "Cyclone idlc: idl/${idl}"
    VERBATIM)
  list(APPEND cyclone_sources ${cyclone_out}/${stem}.c)
endforeach()

add_executable(vantage_cyclone_reader cyclone_reader.c ${cyclone_sources})
target_include_directories(vantage_cyclone_reader PRIVATE ${cyclone_out})
target_link_libraries(vantage_cyclone_reader PRIVATE CycloneDDS::ddsc)
target_compile_options(vantage_cyclone_reader PRIVATE -Wall -Wextra)

add_executable(cyclone_cross_test cyclone_cross_test.cpp)
target_link_libraries(cyclone_cross_test PRIVATE vantage_dds_testing vantage::dds vantage::map nlohmann_json::nlohmann_json
  fmt::fmt GTest::gtest_main vantage::warnings)
target_compile_definitions(cyclone_cross_test PRIVATE VANTAGE_CYCLONE_READER="$<TARGET_FILE:vantage_cyclone_reader>")
add_dependencies(cyclone_cross_test vantage_cyclone_reader)
set(cyclone_test_env "")
if(VANTAGE_SANITIZE)
  set(cyclone_test_env ENVIRONMENT "ASAN_OPTIONS=new_delete_type_mismatch=0")  # as tests/dds: Fast DDS's own mismatch
endif()
gtest_discover_tests(cyclone_cross_test PROPERTIES LABELS dds TIMEOUT 120 DISCOVERY_TIMEOUT 60 ${cyclone_test_env})

# The same digests from a recording, to compare a run Cyclone received with what the recorder wrote (by hand).
add_executable(vantage_mcap_digests mcap_digests.cpp)
target_link_libraries(vantage_mcap_digests PRIVATE vantage::mcap vantage::msg_json fmt::fmt vantage::warnings)
