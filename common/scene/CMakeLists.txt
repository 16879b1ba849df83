# Scene files: what planners may know (SceneSetup) and the ground truth (SceneWorld).
add_library(vantage_scene
  src/primitives.cpp
  src/mesh_io.cpp
  src/cloud_io.cpp
  src/scene.cpp
)
add_library(vantage::scene ALIAS vantage_scene)
target_include_directories(vantage_scene PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(vantage_scene
  PUBLIC vantage::core vantage::geometry vantage::sensor_model
  PRIVATE vantage::config assimp::assimp fmt::fmt vantage::warnings)
set_target_properties(vantage_scene PROPERTIES POSITION_INDEPENDENT_CODE ON)
