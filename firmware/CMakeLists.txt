# Host build of the strut firmware: the portable core (also cross-compiled for the SAMD21 by
# scripts/check_arm_budget.py from arm_sources.txt), the POSIX HAL and the `strut-sil` process,
# the loop benchmark, and the core's Unity-API tests (tests/firmware/test_core_*).
# The board build is platformio.ini (env nano33iot); tests/python/firmware checks that every
# source here is reachable from both builds.
set(TG_FW_FLAGS ${TG_WARNINGS} -fno-exceptions -fno-rtti)

add_library(tg_strut_core STATIC
    core/battery.cpp
    core/clock_sync.cpp
    core/config.cpp
    core/console.cpp
    core/failsafe.cpp
    core/hal_battery.cpp
    core/hal_datagram.cpp
    core/hal_motor.cpp
    core/hal_storage.cpp
    core/hal_strain.cpp
    core/link.cpp
    core/pid.cpp
    core/sensing.cpp
    core/sequencer.cpp
    core/strut.cpp
    core/text.cpp
    core/wiring.cpp)
target_include_directories(tg_strut_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/core)
target_link_libraries(tg_strut_core PUBLIC tg_proto)
target_compile_options(tg_strut_core PRIVATE ${TG_FW_FLAGS})

# The POSIX HAL (the same file names as hal/arduino) and the strut-sil process.
add_library(tg_hal_posix STATIC
    hal/posix/battery_sense.cpp
    hal/posix/clock.cpp
    hal/posix/console_port.cpp
    hal/posix/datagram_link.cpp
    hal/posix/loopback_udp.cpp
    hal/posix/motor_driver.cpp
    hal/posix/plant_model.cpp
    hal/posix/parent_watch.cpp
    hal/posix/plant_port.cpp
    hal/posix/sil_rig.cpp
    hal/posix/storage.cpp
    hal/posix/strain_sensor.cpp)
target_include_directories(tg_hal_posix PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/hal/posix)
target_link_libraries(tg_hal_posix PUBLIC tg_strut_core)
target_compile_options(tg_hal_posix PRIVATE ${TG_FW_FLAGS})

add_executable(strut-sil hal/posix/main.cpp)
target_link_libraries(strut-sil PRIVATE tg_hal_posix)
target_compile_options(strut-sil PRIVATE ${TG_FW_FLAGS})

# Unity-API tests of the core (tests/firmware/test_core_*), against the offline runner; the same
# files run under `pio test -e native`.
set(TG_FW_TEST_DIR ${CMAKE_CURRENT_SOURCE_DIR}/../tests/firmware)
foreach(t pid sensing sequencer failsafe slack console battery outbox)
  tg_add_unity_test(NAME test_core_${t} SOURCES ${TG_FW_TEST_DIR}/test_core_${t}/test_${t}.cpp LIBS tg_hal_posix)
  target_compile_options(test_core_${t} PRIVATE -fno-exceptions -fno-rtti)
endforeach()
# The frame handler against the protocol's golden vectors (their generated header comes with the
# protocol codec's own vector test).
if(EXISTS ${TG_FW_TEST_DIR}/test_protocol_vectors/vectors_gen.h)
  tg_add_unity_test(NAME test_core_vectors SOURCES ${TG_FW_TEST_DIR}/test_core_vectors/test_frames.cpp
                    LIBS tg_hal_posix)
  target_compile_options(test_core_vectors PRIVATE -fno-exceptions -fno-rtti)
endif()

# Benchmark program for firmware/tools/loop_cost.py (callgrind: instructions per control tick).
add_executable(strut-loop-bench tools/loop_bench.cpp)
target_link_libraries(strut-loop-bench PRIVATE tg_hal_posix)
target_compile_options(strut-loop-bench PRIVATE ${TG_FW_FLAGS})

# The strut's TendonPid on a trace from stdin, for the simulator's firmware-mirror check
# (tests/python/sim/test_pid_mirror.py); `--defaults` prints the PID defaults as JSON.
add_executable(tg-pid-trace tools/pid_trace.cpp)
target_link_libraries(tg-pid-trace PRIVATE tg_strut_core)
target_compile_options(tg-pid-trace PRIVATE ${TG_FW_FLAGS})

# tg-slack-trace: the slack rule and stall check (core/failsafe.h TendonGuard) on a one-tendon trace
# from stdin, for checking the simulator's Python mirror line by line (firmware/README.md). Host only.
add_executable(tg-slack-trace tools/slack_trace.cpp)
target_link_libraries(tg-slack-trace PRIVATE tg_strut_core)
target_compile_options(tg-slack-trace PRIVATE ${TG_FW_FLAGS})
add_test(NAME tg_slack_trace_golden
         COMMAND ${CMAKE_COMMAND} -DTOOL=$<TARGET_FILE:tg-slack-trace> -DDIR=${TG_FW_TEST_DIR}/test_core_slack
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/tools/check_slack_trace.cmake)

# The board layer (hal/arduino) on the host against fakes of the Arduino libraries
# (tests/firmware/arduino_host): one regression scenario per board bug, run by ctest.
add_subdirectory(${TG_FW_TEST_DIR}/arduino_host ${CMAKE_CURRENT_BINARY_DIR}/arduino_host)
