# The recorder: a core that writes the MCAP recording (no DDS) and the DDS process vantage_record.
add_library(recorder_core core/src/message_queue.cpp core/src/recording.cpp)
add_library(vantage::recorder_core ALIAS recorder_core)
target_include_directories(recorder_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/core/include)
target_link_libraries(recorder_core PUBLIC vantage::core vantage::mcap PRIVATE vantage::idl_schemas fmt::fmt vantage::warnings)

# The project's version for the recording's metadata: PROJECT_VERSION and, when this is a git
# checkout, `git describe` as of the last configure.
set(vantage_version "${PROJECT_VERSION}")
find_package(Git QUIET)
if(GIT_FOUND)
  execute_process(COMMAND ${GIT_EXECUTABLE} describe --always --dirty --tags
                  WORKING_DIRECTORY ${VANTAGE_SOURCE_DIR} OUTPUT_VARIABLE vantage_git_describe
                  OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET RESULT_VARIABLE vantage_git_result)
  if(vantage_git_result EQUAL 0 AND vantage_git_describe)
    set(vantage_version "${PROJECT_VERSION} (${vantage_git_describe})")
  endif()
endif()

# The node as a library so the DDS test runs it in-process.
add_library(recorder_node STATIC node/recorder_node.cpp)
target_include_directories(recorder_node PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/node)
target_link_libraries(recorder_node PUBLIC recorder_core vantage::dds vantage::idl
                      PRIVATE vantage::logging fmt::fmt vantage::warnings)
add_executable(vantage_record node/main.cpp node/service.cpp)
target_compile_definitions(vantage_record PRIVATE VANTAGE_VERSION="${vantage_version}")
target_link_libraries(vantage_record PRIVATE recorder_node vantage::scene vantage::logging vantage::node fmt::fmt
                      vantage::warnings)
