add_executable(vantage_motion main.cpp service.cpp motion_node.cpp)
target_link_libraries(vantage_motion PRIVATE motion_core vantage::robot vantage::dds vantage::idl vantage::scene
                      vantage::logging vantage::node fmt::fmt vantage::warnings)
