# What a folder needs from outside CMake's find_package: a missing one stops the configure with its
# name and how to get it, instead of the folder's targets or tests being left out without a word.

# vantage_require_npm(<folder> <package>...): the npm packages a folder's node_modules must hold,
# installed from its package-lock.json by deploy/install_deps.sh (npm ci).
function(vantage_require_npm folder)
  foreach(package ${ARGN})
    set(manifest ${folder}/node_modules/${package}/package.json)
    if(NOT EXISTS ${manifest})
      message(FATAL_ERROR "${manifest} is missing: the npm package ${package}, pinned by ${folder}/package-lock.json. "
                          "Run deploy/install_deps.sh, or npm ci --prefix ${folder} --ignore-scripts")
    endif()
  endforeach()
endfunction()

# vantage_require_targets(<target>...): targets another folder defines that this one uses by their
# files (no link or add_dependencies that would name them), so a renamed or dropped one is named here.
function(vantage_require_targets)
  file(RELATIVE_PATH folder ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR})
  foreach(target ${ARGN})
    if(NOT TARGET ${target})
      message(FATAL_ERROR "${folder} needs the target ${target}, which no folder of this configure defines")
    endif()
  endforeach()
endfunction()
