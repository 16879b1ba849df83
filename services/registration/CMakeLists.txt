# Registration: the object model S, ICP against it, fusion, mesh output (core) and the process (node).
add_subdirectory(core)
if(TARGET vantage::dds AND TARGET vantage::idl AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/node/main.cpp)
  add_subdirectory(node)
endif()
