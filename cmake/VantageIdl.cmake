# vantage_idl_library(<target> FILES a.idl b.idl ...)
# Runs fastddsgen ONCE over all the IDL files into one folder of the build tree (fastddsgen 2.3.0
# regenerates an included file beside each includer, so one run avoids duplicate symbols) and
# builds the generated sources as one library. Nothing generated is committed.
find_program(FASTDDSGEN fastddsgen REQUIRED)

function(vantage_idl_library target)
  cmake_parse_arguments(ARG "" "" "FILES" ${ARGN})
  set(out_dir ${CMAKE_CURRENT_BINARY_DIR}/generated)
  set(idl_paths "")
  set(generated "")
  foreach(idl ${ARG_FILES})
    get_filename_component(stem ${idl} NAME_WE)
    list(APPEND idl_paths ${CMAKE_CURRENT_SOURCE_DIR}/${idl})
    list(APPEND generated
      ${out_dir}/${stem}.cxx ${out_dir}/${stem}.h
      ${out_dir}/${stem}PubSubTypes.cxx ${out_dir}/${stem}PubSubTypes.h)
  endforeach()
  add_custom_command(
    OUTPUT ${generated}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${out_dir}
    COMMAND ${FASTDDSGEN} -cs -replace -d ${out_dir} -I ${CMAKE_CURRENT_SOURCE_DIR} ${idl_paths}
    DEPENDS ${idl_paths}
    WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}
    COMMENT "fastddsgen: ${ARG_FILES}"
    VERBATIM)
  add_library(${target} STATIC ${generated})
  target_include_directories(${target} SYSTEM PUBLIC ${out_dir})
  target_link_libraries(${target} PUBLIC fastrtps fastcdr)
  set_target_properties(${target} PROPERTIES POSITION_INDEPENDENT_CODE ON)
endfunction()
