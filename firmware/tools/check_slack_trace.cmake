# ctest check of tg-slack-trace (firmware/CMakeLists.txt): the golden trace of
# tests/firmware/test_core_slack (expected output derived from the slack rule by hand, phase by
# phase, in the input's comments) must come out line for line, and bad input must exit 2 naming
# the line and field.
#   cmake -DTOOL=path/to/tg-slack-trace -DDIR=tests/firmware/test_core_slack -P check_slack_trace.cmake
cmake_minimum_required(VERSION 3.16)
execute_process(COMMAND ${TOOL} INPUT_FILE ${DIR}/slack_trace_in.txt
                OUTPUT_VARIABLE out ERROR_VARIABLE err RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "tg-slack-trace exited ${rc} on the golden trace: ${err}")
endif()
file(READ ${DIR}/slack_trace_expected.txt want)
if(NOT out STREQUAL want)
  string(REPLACE "\n" ";" got_lines "${out}")
  string(REPLACE "\n" ";" want_lines "${want}")
  list(LENGTH want_lines n)
  math(EXPR last "${n} - 1")
  foreach(i RANGE ${last})
    list(GET want_lines ${i} w)
    list(LENGTH got_lines ng)
    set(g "<missing>")
    if(i LESS ng)
      list(GET got_lines ${i} g)
    endif()
    if(NOT g STREQUAL w)
      math(EXPR line "${i} + 1")
      message(FATAL_ERROR "tg-slack-trace: output line ${line}: got '${g}', expected '${w}'")
    endif()
  endforeach()
  message(FATAL_ERROR "tg-slack-trace: output has extra lines")
endif()
execute_process(COMMAND ${TOOL} INPUT_FILE ${DIR}/slack_trace_bad.txt
                OUTPUT_VARIABLE out ERROR_VARIABLE err RESULT_VARIABLE rc)
if(NOT rc EQUAL 2 OR NOT err MATCHES "line 2: field max_pwm: '1.5'")
  message(FATAL_ERROR "tg-slack-trace on a bad max_pwm: exit ${rc}, stderr '${err}' (want 2, naming line 2 and max_pwm)")
endif()
