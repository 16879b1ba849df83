# Source shape checks over the tree itself (no build products): tools/lint/.
find_program(VANTAGE_LINT_PYTHON3 NAMES python3 REQUIRED)
# Functions over 80 lines and files over 600 in common/ and services/*/core fail, unless listed with
# why in tools/lint/lengths_exceptions.txt (issue 33).
add_test(NAME lint_lengths COMMAND ${VANTAGE_LINT_PYTHON3} ${VANTAGE_SOURCE_DIR}/tools/lint/lengths.py
                                   --root ${VANTAGE_SOURCE_DIR})
set_tests_properties(lint_lengths PROPERTIES LABELS unit TIMEOUT 60)
