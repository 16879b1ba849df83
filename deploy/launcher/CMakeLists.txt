add_executable(vantage_launch launcher.cpp)
target_link_libraries(vantage_launch PRIVATE vantage::config vantage::dds_domain vantage::logging CLI11::CLI11 fmt::fmt vantage::warnings)

add_executable(vantage_compare compare.cpp)
target_link_libraries(vantage_compare PRIVATE nlohmann_json::nlohmann_json CLI11::CLI11 fmt::fmt vantage::warnings)
