# cmake -DOUTPUT=<file.cpp> -DFILES=<a.idl;b.idl> -P VantageEmbedIdl.cmake
# Writes a C++ source holding each IDL file's name and text as raw string literals (for the MCAP
# schemas of vantage::idl::schema_idl). Run at build time, so the texts always match idl/.
set(delimiter "vantage_idl")
set(body "")
foreach(path ${FILES})
  get_filename_component(name ${path} NAME)
  file(READ ${path} text)
  string(FIND "${text}" ")${delimiter}\"" clash)
  if(NOT clash EQUAL -1)
    message(FATAL_ERROR "${path} contains the raw string delimiter ')${delimiter}\"'")
  endif()
  string(APPEND body "    {\"${name}\", R\"${delimiter}(${text})${delimiter}\"},\n")
endforeach()
set(content "// Generated from idl/*.idl by cmake/VantageEmbedIdl.cmake at build time; not committed.
#include \"embedded.hpp\"

namespace vantage::idl::detail {

const std::vector<EmbeddedIdl>& embedded_idl() {
  static const std::vector<EmbeddedIdl> files = {
${body}  };
  return files;
}

}  // namespace vantage::idl::detail
")
# Rewrite only on change, so dependents do not rebuild needlessly.
if(EXISTS ${OUTPUT})
  file(READ ${OUTPUT} old)
  if(old STREQUAL content)
    return()
  endif()
endif()
file(WRITE ${OUTPUT} "${content}")
