# vantage_sensor_sim: the simulated scanner process (DDS), plus a file mode without DDS.
# The node logic as a library so the DDS test drives it in-process.
add_library(sensor_sim_node STATIC sensor_sim_node.cpp convert.cpp)
target_include_directories(sensor_sim_node PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(sensor_sim_node PUBLIC sensor_sim_core vantage::dds vantage::idl PRIVATE vantage::logging fmt::fmt
                      vantage::warnings)
add_executable(vantage_sensor_sim main.cpp service.cpp)
target_link_libraries(vantage_sensor_sim PRIVATE sensor_sim_node vantage::robot vantage::scene vantage::logging
                      vantage::node fmt::fmt vantage::warnings)
add_executable(vantage_scan_client scan_client.cpp)
target_link_libraries(vantage_scan_client PRIVATE sensor_sim_core vantage::dds vantage::idl vantage::robot vantage::scene
                      CLI11::CLI11 vantage::warnings)
