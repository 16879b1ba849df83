# The replayer: a core that opens and checks a recording, paces it and matches recorded scans to
# live requests (no DDS), and the DDS process vantage_replay.
add_library(replay_core core/src/recording.cpp core/src/pacing.cpp core/src/scan_archive.cpp)
add_library(vantage::replay_core ALIAS replay_core)
target_include_directories(replay_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/core/include)
target_link_libraries(replay_core PUBLIC vantage::core vantage::mcap PRIVATE vantage::idl_schemas fmt::fmt vantage::warnings)

# The node as a library so the DDS tests run it in-process.
add_library(replay_node STATIC node/player.cpp node/sensor_stand_in.cpp)
target_include_directories(replay_node PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/node)
target_link_libraries(replay_node PUBLIC replay_core vantage::dds vantage::idl
                      PRIVATE vantage::logging fmt::fmt vantage::warnings)
add_executable(vantage_replay node/main.cpp)
target_link_libraries(vantage_replay PRIVATE replay_node vantage::logging vantage::node fmt::fmt vantage::warnings)
