# DDS-recorded integration tests (label replay): the fixture records a short bunny run with the
# launcher (12 views, seed 1, 17-48 s); each test then feeds one service, alone on its own domain, the
# recording's inputs with vantage_replay and compares its output with the recorded one, or checks
# the replayer (the sensor swapped for the recording, a replay recorded again, bad files).
set(replay_run_dir ${CMAKE_CURRENT_BINARY_DIR}/recorded_run)
# --deterministic: fixed work instead of time budgets (docs/deterministic.md), so that the run
# recorded is the same on any machine under any load. With --compute-budget 0 (no budget, the
# planners' own deadlines still timed) a run at load average 13 had no scan registered by ICP,
# and registration's test had nothing to compare. 12 views: the seed-1 deterministic run models
# at views 2 and 3 (exploration scans see nothing of the object).
# Registration's ICP reduces over OpenMP threads in a fixed order: the same thread count in the
# recorded run and in the replays gives the same poses to the bit.
set(replay_env "OMP_NUM_THREADS=2;OMP_WAIT_POLICY=passive")
add_test(NAME replay_record_bunny_run
         COMMAND sh -c "rm -rf '${replay_run_dir}' && exec '$<TARGET_FILE:vantage_launch>' --scene bunny --max-views 12 --seed 1 --deterministic --no-report --out '${replay_run_dir}'")
set_tests_properties(replay_record_bunny_run PROPERTIES FIXTURES_SETUP replay_recording LABELS replay TIMEOUT 300
                     RUN_SERIAL TRUE ENVIRONMENT "${replay_env}")

add_executable(replay_integration_test integration_test.cpp)
target_link_libraries(replay_integration_test PRIVATE vantage_dds_testing vantage::dds vantage::mcap fmt::fmt
                      nlohmann_json::nlohmann_json GTest::gtest_main vantage::warnings)
target_compile_definitions(replay_integration_test PRIVATE VANTAGE_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}"
                                                           VANTAGE_REPLAY_RUN_DIR="${replay_run_dir}")
add_dependencies(replay_integration_test vantage_replay vantage_launch vantage_record vantage_mapping
                 vantage_registration vantage_nbv)
# The tests set the same OpenMP environment for the services they start (integration_test.cpp).
# What they compare does not depend on the machine's load, except the whole pipeline run on the
# recorded sensor: like the system tests, it runs alone.
gtest_discover_tests(replay_integration_test TEST_FILTER "-*OnTheRecordedSensor*"
                     PROPERTIES LABELS replay TIMEOUT 300 FIXTURES_REQUIRED replay_recording)
gtest_discover_tests(replay_integration_test TEST_FILTER "*OnTheRecordedSensor*"
                     PROPERTIES LABELS replay TIMEOUT 400 FIXTURES_REQUIRED replay_recording RUN_SERIAL TRUE)
