add_executable(vantage_evaluate main.cpp)
target_link_libraries(vantage_evaluate PRIVATE evaluator_core vantage::scene vantage::robot CLI11::CLI11 fmt::fmt vantage::warnings)

add_executable(vantage_estimate_audit estimate_audit.cpp)
target_link_libraries(vantage_estimate_audit PRIVATE evaluator_core vantage::nbv_core vantage::scene vantage::robot vantage::map
                      nlohmann_json::nlohmann_json CLI11::CLI11 fmt::fmt vantage::warnings)
