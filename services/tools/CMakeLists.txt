# Small command-line tools around the DDS backbone.
add_executable(vantage_monitor monitor.cpp)
target_link_libraries(vantage_monitor PRIVATE vantage::dds CLI11::CLI11 fmt::fmt vantage::warnings)
