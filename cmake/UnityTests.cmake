# tg_add_unity_test(NAME name SOURCES a.c b.c [LIBS lib...] [WILL_FAIL])
# Builds one Unity-API test program against the offline runner and registers it with ctest.
# Test sources live in tests/firmware/test_<name>/ so that `pio test -e native` finds the same
# files and runs them with the real Unity.
function(tg_add_unity_test)
  cmake_parse_arguments(T "WILL_FAIL" "NAME" "SOURCES;LIBS" ${ARGN})
  add_executable(${T_NAME} ${T_SOURCES})
  target_link_libraries(${T_NAME} PRIVATE unity_offline ${T_LIBS})
  # the test folder's root is on every suite's include path, as under PlatformIO (shared fixtures)
  target_include_directories(${T_NAME} PRIVATE ${PROJECT_SOURCE_DIR}/tests/firmware)
  target_compile_options(${T_NAME} PRIVATE ${TG_WARNINGS})
  add_test(NAME ${T_NAME} COMMAND ${T_NAME})
  if(T_WILL_FAIL)
    set_tests_properties(${T_NAME} PROPERTIES WILL_FAIL TRUE)
  endif()
endfunction()
