if(NOT TARGET vantage_kinematics OR NOT TARGET vantage_scene)
  return()  # built once kinematics and scene exist
endif()
add_library(vantage_robot src/robot.cpp)
add_library(vantage::robot ALIAS vantage_robot)
target_include_directories(vantage_robot PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(vantage_robot PUBLIC vantage::kinematics vantage::scene PRIVATE fmt::fmt vantage::warnings)
