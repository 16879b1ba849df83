# vantage::node: what every service process shares: the common flags, the command-line parse, the
# one catch ladder with the documented exit codes, the participant and the scene's setup (docs/contracts.md, "Service processes").
add_library(vantage_node src/runtime.cpp)
add_library(vantage::node ALIAS vantage_node)
target_include_directories(vantage_node PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(vantage_node PUBLIC vantage::core vantage::dds vantage::scene CLI11::CLI11 PRIVATE vantage::dds_security fmt::fmt vantage::warnings)
