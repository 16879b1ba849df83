add_executable(vantage_coordinator main.cpp service.cpp dds_pipeline.cpp)
target_link_libraries(vantage_coordinator PRIVATE coordinator_core vantage::dds vantage::idl vantage::scene
                      vantage::robot vantage::logging vantage::node fmt::fmt vantage::warnings)
