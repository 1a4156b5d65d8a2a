# libFuzzer targets, built in their own clang tree: `cmake --preset fuzz` and
# `cmake --build --preset fuzz` (target voxnoise_fuzzers), run with `ctest --test-dir build-fuzz -L fuzz`.
# ./run.sh test does all three. Every target is built with ASan + UBSan (cmake/VoxnoiseSanitize.cmake);
# its ctest test runs it for VOXNOISE_FUZZ_SECONDS from a copy of its committed seed corpus
# corpus/<name>/ and fails on any crash, leak, UB report, timeout or out-of-memory.
set(VOXNOISE_FUZZ_SECONDS 30 CACHE STRING "Seconds each fuzz target runs under ctest")
add_custom_target(voxnoise_fuzzers)

# voxnoise_fuzzer(<name> LIBS <targets...> [INCLUDES <dirs...>] [MAX_LEN <bytes>])
# fuzz_<name>.cpp, when it exists (the targets are written on several branches). A library that
# is not a target of this tree stops the configure: a fuzzer must never be left out unnoticed.
function(voxnoise_fuzzer name)
  cmake_parse_arguments(F "" "MAX_LEN" "LIBS;INCLUDES" ${ARGN})
  set(src ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_${name}.cpp)
  if(NOT EXISTS ${src})
    return()
  endif()
  foreach(lib IN LISTS F_LIBS)
    if(lib MATCHES "::" AND NOT TARGET ${lib})
      message(FATAL_ERROR "VoxNoise: tests/fuzz/fuzz_${name}.cpp needs ${lib}, which this tree does not define: "
                          "correct its LIBS in tests/fuzz/CMakeLists.txt")
    endif()
  endforeach()
  if(NOT IS_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name})
    message(FATAL_ERROR "VoxNoise: tests/fuzz/fuzz_${name}.cpp has no seed corpus tests/fuzz/corpus/${name}/")
  endif()
  add_executable(fuzz_${name} ${src})
  target_link_libraries(fuzz_${name} PRIVATE ${F_LIBS} voxnoise::warnings)
  target_include_directories(fuzz_${name} PRIVATE ${F_INCLUDES})
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  add_dependencies(voxnoise_fuzzers fuzz_${name})
  if(NOT F_MAX_LEN)
    set(F_MAX_LEN 65536)
  endif()
  add_test(NAME fuzz.${name}
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/run_fuzzer.sh $<TARGET_FILE:fuzz_${name}>
            ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name} ${CMAKE_CURRENT_BINARY_DIR}/artifacts/${name}
            ${VOXNOISE_FUZZ_SECONDS} ${F_MAX_LEN})
  # Two fuzzers at once on 2 cores is what ctest -j2 does; each is one process (no -jobs).
  set_tests_properties(fuzz.${name} PROPERTIES LABELS "fuzz;robust" TIMEOUT 600)
endfunction()

# The targets and the libraries that hold what they fuzz.
voxnoise_fuzzer(json_lines LIBS voxnoise::volumes INCLUDES ${PROJECT_SOURCE_DIR}/volumes/src MAX_LEN 1048576)
voxnoise_fuzzer(scene LIBS voxnoise::volumes)
voxnoise_fuzzer(grid LIBS voxnoise::volumes)
# The fast back-end's leaf bytes: volumes/src (vdb_serialize.h, leaf_blosc.h), tests/common (vdb_bytes.h).
list(APPEND CMAKE_MODULE_PATH /usr/lib/x86_64-linux-gnu/cmake/OpenVDB)
find_package(OpenVDB REQUIRED)
voxnoise_fuzzer(leaf_bytes LIBS voxnoise::volumes OpenVDB::openvdb ${BLOSC_LIBRARY}
                INCLUDES ${PROJECT_SOURCE_DIR}/volumes/src ${PROJECT_SOURCE_DIR}/tests/common MAX_LEN 16384)
target_compile_definitions(fuzz_leaf_bytes PRIVATE VOXNOISE_FAST_IO=$<BOOL:${VOXNOISE_FAST_IO_BUILT}>)
voxnoise_fuzzer(mesh LIBS voxnoise::io)     # Assimp comes with voxnoise::io's own link
voxnoise_fuzzer(sample LIBS voxnoise::cli)  # tools/cli/sample_input.cpp
