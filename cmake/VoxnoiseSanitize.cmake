# Sanitizer and fuzzer builds (issue 16). Both apply to every target of the tree, libraries
# included, so that a bad read inside noise/ or volumes/ is caught where it happens.
#
#   -DVOXNOISE_SANITIZE=address,undefined   the whole suite under ASan + UBSan (preset `asan`)
#   -DVOXNOISE_BUILD_FUZZERS=ON             libFuzzer targets of tests/fuzz (preset `fuzz`, clang only)
#
# The run-time options (halt on the first UB report, the leak and UB suppression files of
# tests/sanitizers/) are compiled into every executable by sanitizer_defaults.cpp, so they hold
# however a program is started: by ctest, by a test through std::system / popen, by a Slurm job
# or by Blender's Python. ASAN_OPTIONS / LSAN_OPTIONS / UBSAN_OPTIONS in the environment still
# override them, flag by flag.
set(VOXNOISE_SANITIZE "" CACHE STRING "Sanitizers for every target, e.g. address,undefined (empty: none)")
option(VOXNOISE_BUILD_FUZZERS "Build the libFuzzer targets of tests/fuzz (clang; implies ASan + UBSan)" OFF)

if(VOXNOISE_BUILD_FUZZERS)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "VoxNoise: VOXNOISE_BUILD_FUZZERS needs clang (libFuzzer): configure with "
                        "CC=clang CXX=clang++ (packages clang, libclang-rt-14-dev), e.g. `cmake --preset fuzz`")
  endif()
  if(VOXNOISE_SANITIZE STREQUAL "")
    set(VOXNOISE_SANITIZE "address,undefined" CACHE STRING "" FORCE)
  endif()
  # Libraries get the coverage instrumentation but not libFuzzer's main(); the fuzz targets add
  # -fsanitize=fuzzer when they link (tests/fuzz/CMakeLists.txt).
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

if(NOT VOXNOISE_SANITIZE STREQUAL "")
  # -fno-sanitize-recover: a UB report stops the program (exit 1 and the report), so a test fails
  # on it instead of printing it and passing. Frame pointers give whole stacks in the reports.
  add_compile_options(-fsanitize=${VOXNOISE_SANITIZE} -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=${VOXNOISE_SANITIZE})
  add_compile_definitions(VOXNOISE_SANITIZED=1 VOXNOISE_SANITIZER_DIR="${PROJECT_SOURCE_DIR}/tests/sanitizers")
endif()

# voxnoise_sanitizer_defaults(): add sanitizer_defaults.cpp to every executable defined so far,
# in every directory of the tree. Called once, at the end of the top-level CMakeLists.txt.
function(voxnoise_sanitizer_defaults)
  if(VOXNOISE_SANITIZE STREQUAL "")
    return()
  endif()
  set(dirs ${PROJECT_SOURCE_DIR})
  while(dirs)
    list(POP_FRONT dirs dir)
    get_property(sub DIRECTORY ${dir} PROPERTY SUBDIRECTORIES)
    list(APPEND dirs ${sub})
    get_property(targets DIRECTORY ${dir} PROPERTY BUILDSYSTEM_TARGETS)
    foreach(t IN LISTS targets)
      get_target_property(type ${t} TYPE)
      if(type STREQUAL "EXECUTABLE")
        target_sources(${t} PRIVATE ${PROJECT_SOURCE_DIR}/tests/sanitizers/sanitizer_defaults.cpp)
        if(t STREQUAL "voxnoise-render")  # VTK and the GL driver: see sanitizer_defaults.cpp
          target_compile_definitions(${t} PRIVATE VOXNOISE_SANITIZER_NO_LEAKS=1)
        endif()
      endif()
    endforeach()
  endwhile()
endfunction()
