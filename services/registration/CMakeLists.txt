# Registration: the object model S, ICP against it, fusion, mesh output (core) and the process (node).
add_subdirectory(core)
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/node/CMakeLists.txt AND TARGET vantage::dds)
  add_subdirectory(node)
endif()
