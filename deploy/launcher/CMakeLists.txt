add_executable(vantage_launch launcher.cpp)
target_link_libraries(vantage_launch PRIVATE vantage::config vantage::logging CLI11::CLI11 fmt::fmt vantage::warnings)
