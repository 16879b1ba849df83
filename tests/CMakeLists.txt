# unit/<area>: one core library, no DDS.  dds/: real participants.  system/: real executables.
# bench/<area>: benchmarks (label bench, short settings under ctest).
foreach(area core geometry config sensor_model scene kinematics map mcap dds node sensor_sim scip arm_sim evaluator
             mapping registration nbv motion coordinator recorder tools replay launcher)
  foreach(kind unit bench)
    if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${kind}/${area}/CMakeLists.txt)
      add_subdirectory(${kind}/${area})
    endif()
  endforeach()
endforeach()
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/mcap_reference/CMakeLists.txt)
  add_subdirectory(mcap_reference)
endif()
foreach(kind dds system security deterministic replay multihost cyclone browser fuzz flood)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${kind}/CMakeLists.txt)
    add_subdirectory(${kind})
  endif()
endforeach()
