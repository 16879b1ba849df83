add_executable(vantage_report main.cpp)
target_link_libraries(vantage_report PRIVATE coordinator_core evaluator_core vantage::scene vantage::robot
                      vantage::logging vantage::mcap nlohmann_json::nlohmann_json CLI11::CLI11 fmt::fmt vantage::warnings)
