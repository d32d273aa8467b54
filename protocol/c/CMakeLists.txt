# The protocol's C codec (protocol/c): the library the firmware links, the host-only tg-proto CLI,
# their Unity-API tests (tests/firmware/test_protocol_*), the generated-files check and, when
# clang with libFuzzer is available, a bounded fuzzing run.
set(TG_PROTO_SOURCES
    src/tg_codec.c
    src/tg_blake2s.c
    src/tg_replay.c
    src/tg_names.c
    src/tg_proto_tables.c)
add_library(tg_proto STATIC ${TG_PROTO_SOURCES})
target_include_directories(tg_proto PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_options(tg_proto PRIVATE ${TG_WARNINGS})

# The public headers must compile as C++ too (the firmware core is C++), warnings as errors.
add_library(tg_proto_cxx_header_check OBJECT tools/cxx_header_check.cpp)
target_include_directories(tg_proto_cxx_header_check PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_options(tg_proto_cxx_header_check PRIVATE ${TG_WARNINGS})

# Host-only command line: JSON <-> hex (the same contract as the Python `tensegrity-proto`).
add_executable(tg-proto tools/tg_proto_cli.c tools/tg_json.c tools/tg_frame_json.c)
target_link_libraries(tg-proto PRIVATE tg_proto)
target_compile_options(tg-proto PRIVATE ${TG_WARNINGS})

# Host-only test driver of the C BLAKE2s for the pytest cross-check against Python's hashlib.
add_executable(tg-blake2s tools/tg_blake2s_cli.c)
target_link_libraries(tg-blake2s PRIVATE tg_proto)
target_compile_options(tg-blake2s PRIVATE ${TG_WARNINGS})

# The committed generated files (C tables, vector header) must be what gen_c.py writes now.
add_test(NAME protocol_c_generated_up_to_date
         COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/protocol/tools/gen_c.py --check)

set(TG_FW_TESTS ${PROJECT_SOURCE_DIR}/tests/firmware)
tg_add_unity_test(NAME test_protocol_blake2s SOURCES ${TG_FW_TESTS}/test_protocol_blake2s/test_blake2s.c LIBS tg_proto)
tg_add_unity_test(NAME test_protocol_codec SOURCES ${TG_FW_TESTS}/test_protocol_codec/test_codec.c LIBS tg_proto)
tg_add_unity_test(NAME test_protocol_replay SOURCES ${TG_FW_TESTS}/test_protocol_replay/test_replay.c LIBS tg_proto)
if(EXISTS ${TG_FW_TESTS}/test_protocol_vectors/vectors_gen.h)
  tg_add_unity_test(NAME test_protocol_vectors SOURCES ${TG_FW_TESTS}/test_protocol_vectors/test_vectors.c
                    LIBS tg_proto)
endif()

include(${CMAKE_CURRENT_SOURCE_DIR}/fuzz.cmake)
