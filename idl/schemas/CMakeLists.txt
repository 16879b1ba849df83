# vantage::idl_schemas: every message type's self-contained IDL text, for MCAP Schema records.
# The .idl files are embedded into a generated source at build time (cmake/VantageEmbedIdl.cmake).
set(embedded ${CMAKE_CURRENT_BINARY_DIR}/embedded_idl.cpp)
add_custom_command(
  OUTPUT ${embedded}
  COMMAND ${CMAKE_COMMAND} -DOUTPUT=${embedded} "-DFILES=${VANTAGE_IDL_PATHS}"
          -P ${PROJECT_SOURCE_DIR}/cmake/VantageEmbedIdl.cmake
  DEPENDS ${VANTAGE_IDL_PATHS} ${PROJECT_SOURCE_DIR}/cmake/VantageEmbedIdl.cmake
  COMMENT "embedding idl/*.idl for MCAP schemas"
  VERBATIM)
add_library(vantage_idl_schemas src/schemas.cpp ${embedded})
add_library(vantage::idl_schemas ALIAS vantage_idl_schemas)
target_include_directories(vantage_idl_schemas PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(vantage_idl_schemas PUBLIC vantage::core PRIVATE fmt::fmt vantage::warnings)
set_target_properties(vantage_idl_schemas PROPERTIES POSITION_INDEPENDENT_CODE ON)
