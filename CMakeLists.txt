# Host build of every C/C++ part: the protocol codec, the portable firmware core, the POSIX HAL
# (strut-sil) and their Unity-API tests, registered with ctest. The board build is platformio.ini;
# the Cortex-M0+ size/budget check is scripts/check_arm_budget.py (run as the ctest test
# arm_m0plus_budget, below).
cmake_minimum_required(VERSION 3.20)
project(tensegrity C CXX)

set(CMAKE_C_STANDARD 99)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(TG_SANITIZE "Build host code with AddressSanitizer and UBSan" ON)

# The host build is stricter than the board: warnings are errors, sanitizers on.
set(TG_WARNINGS -Wall -Wextra -Werror -Wshadow -Wdouble-promotion -Wformat=2 -Wundef)
if(TG_SANITIZE)
  set(TG_SAN_FLAGS -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_compile_options(${TG_SAN_FLAGS})
  add_link_options(${TG_SAN_FLAGS})
endif()

find_package(Python3 REQUIRED COMPONENTS Interpreter)
enable_testing()
include(cmake/UnityTests.cmake)

# The offline Unity-compatible runner (the real Unity runs under `pio test -e native`).
add_subdirectory(tests/unity_offline)

# Each part owns its CMakeLists.txt; a part not written yet is skipped.
foreach(part protocol/c firmware)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${part}/CMakeLists.txt)
    add_subdirectory(${part})
  endif()
endforeach()

# The real board image (Arduino core + libraries + our firmware) from ../shared/board-sdk, as
# PlatformIO builds it: no diagnostic in our files, flash / static RAM budget. Skipped (ctest
# shows "Not Run: skipped") only when the SDK folder is absent.
add_test(NAME board_image
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/scripts/build_board_image.py
                 --build-dir ${CMAKE_CURRENT_BINARY_DIR}/board)
set_tests_properties(board_image PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 900)

# Cortex-M0+ cross build of the portable code: flash/RAM budget, no double, no heap.
add_test(NAME arm_m0plus_budget
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/scripts/check_arm_budget.py
                 --build-dir ${CMAKE_CURRENT_BINARY_DIR}/arm)
