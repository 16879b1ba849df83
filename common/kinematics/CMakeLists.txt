add_library(vantage_kinematics
  src/arm_model.cpp
  src/builtin_arms.cpp
  src/ik.cpp
  src/shapes.cpp
  src/collision_model.cpp)
add_library(vantage::kinematics ALIAS vantage_kinematics)
target_include_directories(vantage_kinematics PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_include_directories(vantage_kinematics SYSTEM PRIVATE ${urdfdom_INCLUDE_DIRS})
target_link_libraries(vantage_kinematics
  PUBLIC vantage::core vantage::geometry Eigen3::Eigen
  PRIVATE urdfdom::urdfdom_model assimp::assimp fcl vantage::warnings)
# Where the built-in "kuka_kr5_sixx_r650" finds its URDF and meshes.
target_compile_definitions(vantage_kinematics PRIVATE VANTAGE_ROBOTS_DIR="${VANTAGE_SOURCE_DIR}/config/robots")
set_target_properties(vantage_kinematics PROPERTIES POSITION_INDEPENDENT_CODE ON)
