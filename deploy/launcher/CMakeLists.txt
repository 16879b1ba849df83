# The launcher checks a scene with the services' own loaders (scene, robot) and watches its DDS
# domain for another run (dds).
add_executable(vantage_launch launcher.cpp front_door.cpp)
target_link_libraries(vantage_launch PRIVATE vantage::config vantage::scene vantage::robot vantage::dds vantage::dds_domain
                      vantage::logging nlohmann_json::nlohmann_json CLI11::CLI11 fmt::fmt vantage::warnings)

add_executable(vantage_compare compare.cpp)
target_link_libraries(vantage_compare PRIVATE nlohmann_json::nlohmann_json CLI11::CLI11 fmt::fmt vantage::warnings)
