# unit/<area>: one core library, no DDS.  dds/: real participants.  system/: real executables.
# bench/<area>: benchmarks (label bench, short settings under ctest). Every folder is named: a
# missing one stops the configure with its name instead of dropping its tests without a word.

# The tests' one polling wait and one command runner (tests/dds/support/wait.hpp, run_command.hpp,
# header only), for any test folder.
add_library(vantage_test_wait INTERFACE)
target_include_directories(vantage_test_wait INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/dds)

foreach(area core geometry config sensor_model scene kinematics map mcap dds node sensor_sim scip arm_sim evaluator
             mapping registration nbv motion coordinator recorder tools replay launcher)
  add_subdirectory(unit/${area})
endforeach()
foreach(area dds kinematics map mcap motion nbv recorder registration sensor_sim)
  add_subdirectory(bench/${area})
endforeach()
add_subdirectory(mcap_reference)
foreach(kind dds system security deterministic replay multihost cyclone browser fuzz flood lint)
  add_subdirectory(${kind})
endforeach()
