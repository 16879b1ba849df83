# vantage_arm_sim: the simulated arm process (DDS), plus a one-move mode without DDS.
add_executable(vantage_arm_sim main.cpp service.cpp arm_sim_node.cpp convert.cpp)
target_link_libraries(vantage_arm_sim PRIVATE arm_sim_core vantage::dds vantage::idl vantage::robot vantage::scene
                      vantage::logging vantage::node fmt::fmt vantage::warnings)
