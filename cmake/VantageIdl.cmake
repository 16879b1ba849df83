# vantage_idl_library(<target> FILES a.idl b.idl ... [INCLUDE_PREFIX vantage/msg])
# Runs fastddsgen ONCE over all the IDL files into one folder of the build tree (fastddsgen 2.3.0
# regenerates an included file beside each includer, so one run avoids duplicate symbols) and
# builds the generated sources as one static library. Nothing generated is committed.
#
# Checked against fastddsgen 2.3.0 (Debian 12):
#  - it writes <stem>.h/.cxx and <stem>PubSubTypes.h/.cxx per IDL file (no TypeObject files unless
#    -typeobject, which we do not need: types are registered statically);
#  - it does not create its output folder, and without -cs it matches names case-insensitively;
#  - generated headers include each other as "<stem>.h" (quoted, same folder), so the files go into
#    <build>/generated/<INCLUDE_PREFIX>/ and users write #include <vantage/msg/sensor.h>;
#  - IDL files need include guards (#ifndef) when one is included twice, e.g. via two others.
find_program(FASTDDSGEN fastddsgen REQUIRED)

function(vantage_idl_library target)
  cmake_parse_arguments(ARG "" "INCLUDE_PREFIX" "FILES" ${ARGN})
  if(NOT ARG_INCLUDE_PREFIX)
    set(ARG_INCLUDE_PREFIX vantage/msg)
  endif()
  set(include_root ${CMAKE_CURRENT_BINARY_DIR}/generated)
  set(out_dir ${include_root}/${ARG_INCLUDE_PREFIX})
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
  target_include_directories(${target} SYSTEM PUBLIC ${include_root})
  target_link_libraries(${target} PUBLIC fastrtps fastcdr)
  # Generated code is not ours to fix: no project warnings on it.
  target_compile_options(${target} PRIVATE -w)
  set_target_properties(${target} PROPERTIES POSITION_INDEPENDENT_CODE ON)
endfunction()
