add_executable(vantage_evaluate main.cpp)
target_link_libraries(vantage_evaluate PRIVATE evaluator_core vantage::scene vantage::robot CLI11::CLI11 fmt::fmt vantage::warnings)
