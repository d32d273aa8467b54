# The libFuzzer harness of the decoder + replay guard (protocol/fuzz/fuzz_decode.c) and its bounded
# ctest run. The host build uses gcc; libFuzzer needs clang, so the harness is built by a custom
# command with clang -fsanitize=fuzzer,address,undefined, and only when a probe program links
# with it (CI installs clang and libclang-rt-14-dev through scripts/setup.sh).
find_program(TG_CLANG NAMES clang clang-14)
set(TG_HAVE_LIBFUZZER OFF)
if(TG_CLANG)
  set(_probe_dir ${CMAKE_CURRENT_BINARY_DIR}/fuzz_probe)
  file(MAKE_DIRECTORY ${_probe_dir})
  file(WRITE ${_probe_dir}/probe.c
       "#include <stddef.h>\n#include <stdint.h>\nint LLVMFuzzerTestOneInput(const uint8_t *d, size_t n) { (void)d; (void)n; return 0; }\n")
  execute_process(COMMAND ${TG_CLANG} -fsanitize=fuzzer,address,undefined ${_probe_dir}/probe.c -o ${_probe_dir}/probe
                  RESULT_VARIABLE _probe_rc OUTPUT_QUIET ERROR_QUIET)
  if(_probe_rc EQUAL 0)
    set(TG_HAVE_LIBFUZZER ON)
  endif()
endif()

if(TG_HAVE_LIBFUZZER)
  message(STATUS "protocol/c: libFuzzer found (${TG_CLANG}); fuzz_decode and its bounded ctest run are on")
  set(_fuzz_src ${PROJECT_SOURCE_DIR}/protocol/fuzz/fuzz_decode.c)
  list(TRANSFORM TG_PROTO_SOURCES PREPEND ${CMAKE_CURRENT_SOURCE_DIR}/ OUTPUT_VARIABLE _codec_src)
  file(GLOB _codec_headers ${CMAKE_CURRENT_SOURCE_DIR}/include/*.h ${CMAKE_CURRENT_SOURCE_DIR}/src/*.h)
  file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/fuzz)
  add_custom_command(
    OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/fuzz/fuzz_decode
    COMMAND ${TG_CLANG} -std=c99 -Wall -Wextra -Werror -O1 -g -fsanitize=fuzzer,address,undefined
            -fno-sanitize-recover=all -I${CMAKE_CURRENT_SOURCE_DIR}/include -I${CMAKE_CURRENT_SOURCE_DIR}/src
            ${_fuzz_src} ${_codec_src} -o ${CMAKE_CURRENT_BINARY_DIR}/fuzz/fuzz_decode
    DEPENDS ${_fuzz_src} ${_codec_src} ${_codec_headers}
    COMMENT "Building the libFuzzer harness fuzz_decode with clang"
    VERBATIM)
  add_custom_target(fuzz_decode ALL DEPENDS ${CMAKE_CURRENT_BINARY_DIR}/fuzz/fuzz_decode)
  set(TG_FUZZ_SECONDS 20 CACHE STRING "seconds of the bounded fuzzing run inside ctest")
  add_test(NAME protocol_fuzz_decode
           COMMAND bash ${PROJECT_SOURCE_DIR}/protocol/fuzz/run_fuzz.sh
                   --fuzzer ${CMAKE_CURRENT_BINARY_DIR}/fuzz/fuzz_decode --seconds ${TG_FUZZ_SECONDS}
                   --work ${CMAKE_CURRENT_BINARY_DIR}/fuzz_work)
  set_tests_properties(protocol_fuzz_decode PROPERTIES TIMEOUT 300)
else()
  message(STATUS "protocol/c: clang with libFuzzer not found; the fuzzing test is off (scripts/setup.sh installs it)")
endif()
