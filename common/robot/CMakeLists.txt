add_library(vantage_robot src/robot.cpp src/world_collision.cpp)
add_library(vantage::robot ALIAS vantage_robot)
target_include_directories(vantage_robot PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
# FCL is PRIVATE: no FCL type appears in the public headers.
target_link_libraries(vantage_robot PUBLIC vantage::kinematics vantage::scene PRIVATE fcl fmt::fmt vantage::warnings)
set_target_properties(vantage_robot PROPERTIES POSITION_INDEPENDENT_CODE ON)
