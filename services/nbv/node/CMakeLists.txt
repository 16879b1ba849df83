# The node's code as a library so that the DDS test can run it in-process.
add_library(nbv_node_lib STATIC nbv_node.cpp convert.cpp)
target_include_directories(nbv_node_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(nbv_node_lib PUBLIC nbv_core vantage::dds vantage::idl vantage::scene
                      PRIVATE vantage::robot vantage::config vantage::logging fmt::fmt vantage::warnings)

add_executable(vantage_nbv main.cpp service.cpp)
target_link_libraries(vantage_nbv PRIVATE nbv_node_lib vantage::node vantage::warnings)
