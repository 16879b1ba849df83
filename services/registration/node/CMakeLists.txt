# The DDS process vantage_registration; its code is a library so a DDS test can run it in-process.
add_library(registration_node_lib STATIC registration_node.cpp convert.cpp)
target_include_directories(registration_node_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(registration_node_lib PUBLIC registration_core vantage::dds vantage::idl vantage::scene
                      PRIVATE vantage::logging fmt::fmt vantage::warnings)
add_executable(vantage_registration main.cpp service.cpp)
target_link_libraries(vantage_registration PRIVATE registration_node_lib vantage::scene vantage::robot vantage::kinematics vantage::logging vantage::node
                      fmt::fmt vantage::warnings)
