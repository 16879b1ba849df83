add_executable(vantage_nbv main.cpp nbv_node.cpp convert.cpp)
target_link_libraries(vantage_nbv PRIVATE nbv_core vantage::dds vantage::idl vantage::scene vantage::config
                      vantage::logging CLI11::CLI11 fmt::fmt vantage::warnings)
