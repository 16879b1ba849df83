# Deterministic mode end to end (docs/deterministic.md). The fixture records a short deterministic
# bunny run (8 views, seed 1: its first iterations explore, then modelling and near views); the
# tests run the pipeline again on that seed with every core busy (label system), on the recorded
# sensor through vantage_replay --as sensor_sim (replay test 4) and with another seed (replay test 5).
set(det_views 8)
set(det_run_dir ${CMAKE_CURRENT_BINARY_DIR}/recorded_run)
add_test(NAME deterministic_record_run
         COMMAND sh -c "rm -rf '${det_run_dir}' && exec '$<TARGET_FILE:vantage_launch>' --scene bunny --max-views ${det_views} --seed 1 --deterministic --no-report --out '${det_run_dir}'")
set_tests_properties(deterministic_record_run PROPERTIES FIXTURES_SETUP deterministic_recording LABELS "system;replay"
                     TIMEOUT 300 RUN_SERIAL TRUE)

add_executable(deterministic_test deterministic_test.cpp)
target_link_libraries(deterministic_test PRIVATE vantage_dds_testing vantage::dds nlohmann_json::nlohmann_json GTest::gtest_main
                      Threads::Threads vantage::warnings)
target_compile_definitions(deterministic_test PRIVATE VANTAGE_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}"
                                                      VANTAGE_DETERMINISTIC_RUN_DIR="${det_run_dir}"
                                                      VANTAGE_DETERMINISTIC_VIEWS=${det_views})
add_dependencies(deterministic_test vantage_launch vantage_record vantage_mcap_cli)

set(det_replay_tests AnotherSeedIsReportedDivergingAtTheRightIteration AShorterRunIsReportedDivergingWhereItStopped)
add_dependencies(deterministic_test vantage_replay)
list(APPEND det_replay_tests TheRecordedSensorReproducesTheRecordedViews)
foreach(name TheSameSeedUnderLoadGivesTheSameRun ${det_replay_tests})
  set(label replay)
  if(name STREQUAL "TheSameSeedUnderLoadGivesTheSameRun")
    set(label system)
  endif()
  add_test(NAME deterministic.${name} COMMAND deterministic_test --gtest_filter=DeterministicRun.${name})
  set_tests_properties(deterministic.${name} PROPERTIES LABELS ${label} TIMEOUT 600 RUN_SERIAL TRUE
                       FIXTURES_REQUIRED deterministic_recording)
endforeach()

# vantage_estimate_audit on the recorded run: it reads the run's model, map and NBV journal, and
# giving frontier voxels up can only raise the estimate (the cells leave its denominator).
add_test(NAME estimate_audit_on_the_recorded_run
         COMMAND sh -c "out=$('$<TARGET_FILE:vantage_estimate_audit>' --run-dir '${det_run_dir}') || exit 1; echo \"$out\"; echo \"$out\" | awk '/^estimate/ { found = 1; ok = ($7 + 0 >= $2 + 0) && ($2 + 0 > 0) } END { exit !(found && ok) }'")
set_tests_properties(estimate_audit_on_the_recorded_run PROPERTIES LABELS system TIMEOUT 300 FIXTURES_REQUIRED deterministic_recording)
