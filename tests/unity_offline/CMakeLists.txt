add_library(unity_offline STATIC unity.c)
target_include_directories(unity_offline PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_options(unity_offline PRIVATE ${TG_WARNINGS})

# The runner must fail a test whose assertion fails, and pass one whose assertions hold:
# tests/runner_selftest holds both programs and a checker that reads their output.
add_executable(unity_selftest_pass ${PROJECT_SOURCE_DIR}/tests/runner_selftest/selftest_pass.c)
target_link_libraries(unity_selftest_pass PRIVATE unity_offline)
add_executable(unity_selftest_fail ${PROJECT_SOURCE_DIR}/tests/runner_selftest/selftest_fail.c)
target_link_libraries(unity_selftest_fail PRIVATE unity_offline)
add_test(NAME unity_runner_selftest
         COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/tests/runner_selftest/check_runner.py
                 $<TARGET_FILE:unity_selftest_pass> $<TARGET_FILE:unity_selftest_fail>)
