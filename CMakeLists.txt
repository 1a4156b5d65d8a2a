cmake_minimum_required(VERSION 3.22)
project(VoxNoise VERSION 0.1.0 LANGUAGES C CXX
        DESCRIPTION "Fractal 3D/4D noise into sparse OpenVDB volumes")

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(VOXNOISE_BUILD_VOLUMES "Build volumes/ (OpenVDB, TBB) and the cloud commands" ON)
option(VOXNOISE_BUILD_GPU "Build gpu/ (OSMesa offscreen GL)" ON)
option(VOXNOISE_BUILD_RENDER "Build tools/render (VTK)" ON)
option(VOXNOISE_BUILD_REPORTS "Build tools/report: voxnoise report (accuracy, stability, figures; FreeType)" ON)
option(VOXNOISE_BUILD_TESTS "Build the GoogleTest suite" ON)
option(VOXNOISE_TEST_BLENDER "Test the cloud files in Blender (tests/blender, package blender)" ON)
option(VOXNOISE_BUILD_BENCHMARKS "Build voxnoise_bench (Google Benchmark)" OFF)
option(VOXNOISE_BUILD_PYTHON "Build the voxnoise Python module and the Blender add-on zip (python/; where Python 3 and pybind11 are found)" ON)

# Compile through ccache where it is installed (scripts/setup.sh installs it): a second build tree,
# or a fresh clone in another folder, reuses the objects of the first (base_dir makes the paths
# relative, nohashdir keeps the build folder out of the key of -g objects).
option(VOXNOISE_CCACHE "Compile through ccache when it is installed" ON)
find_program(VOXNOISE_CCACHE_PROGRAM ccache)
if(VOXNOISE_CCACHE AND VOXNOISE_CCACHE_PROGRAM AND NOT CMAKE_CXX_COMPILER_LAUNCHER)
  foreach(lang C CXX)
    set(CMAKE_${lang}_COMPILER_LAUNCHER ${CMAKE_COMMAND} -E env CCACHE_BASEDIR=${CMAKE_SOURCE_DIR} CCACHE_NOHASHDIR=1
        ${VOXNOISE_CCACHE_PROGRAM})
  endforeach()
endif()

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(VoxnoiseWarnings)
include(VoxnoiseDependency)
include(VoxnoiseSanitize)  # VOXNOISE_SANITIZE, VOXNOISE_BUILD_FUZZERS
include(GNUInstallDirs)

add_subdirectory(noise)
add_subdirectory(io)
if(VOXNOISE_BUILD_VOLUMES AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/volumes/CMakeLists.txt)
  add_subdirectory(volumes)
endif()
if(VOXNOISE_BUILD_GPU AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/gpu/CMakeLists.txt)
  add_subdirectory(gpu)
endif()
add_subdirectory(tools)

if(VOXNOISE_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(VOXNOISE_BUILD_BENCHMARKS)
  add_subdirectory(tests/bench)
endif()
if(VOXNOISE_BUILD_FUZZERS)
  enable_testing()
  add_subdirectory(tests/fuzz)
endif()
if(VOXNOISE_BUILD_PYTHON AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/python/CMakeLists.txt)
  add_subdirectory(python)
endif()
voxnoise_sanitizer_defaults()  # last: it walks every executable defined above
