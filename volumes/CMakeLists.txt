# volumes/: scenes, sparse OpenVDB fills of fractal noise, files for Blender (target voxnoise::volumes).
list(APPEND CMAKE_MODULE_PATH /usr/lib/x86_64-linux-gnu/cmake/OpenVDB)
find_package(OpenVDB QUIET)
voxnoise_require(OpenVDB_FOUND "OpenVDB (FindOpenVDB.cmake, libopenvdb)" libopenvdb-dev VOXNOISE_BUILD_VOLUMES)
find_package(TBB QUIET)
voxnoise_require(TBB_FOUND "oneTBB" libtbb-dev VOXNOISE_BUILD_VOLUMES)
# Blosc directly: vdb_serialize.cpp compresses the leaves with the call OpenVDB's io makes.
find_path(BLOSC_INCLUDE_DIR blosc.h)
find_library(BLOSC_LIBRARY blosc)
voxnoise_require(BLOSC_INCLUDE_DIR "Blosc (blosc.h)" libblosc-dev VOXNOISE_BUILD_VOLUMES)
voxnoise_require(BLOSC_LIBRARY "Blosc (libblosc)" libblosc-dev VOXNOISE_BUILD_VOLUMES)
# LZ4's static library (liblz4-dev): leaf_blosc.cpp writes Blosc's frame around LZ4's fastReset
# compressor, which only the static library exports. Without it the leaves go through Blosc.
find_path(LZ4_INCLUDE_DIR lz4.h)
find_library(LZ4_STATIC_LIBRARY NAMES liblz4.a)
find_package(nlohmann_json QUIET)
find_package(OpenEXR QUIET CONFIG)
voxnoise_require(OpenEXR_FOUND "OpenEXR" libopenexr-dev VOXNOISE_BUILD_VOLUMES)
voxnoise_require(nlohmann_json_FOUND "nlohmann_json" nlohmann-json3-dev VOXNOISE_BUILD_VOLUMES)

add_library(voxnoise_volumes STATIC
  src/scene.cpp
  src/json_lines.cpp
  src/density.cpp
  src/leaf_candidates.cpp
  src/octave_plan.cpp
  src/fill_kernels.cpp
  src/fill.cpp
  src/frame_grids.cpp
  src/grids.cpp
  src/frame_writer.cpp
  src/look_stats.cpp
  src/light.cpp
  src/grid_io.cpp
  src/grid_data.cpp
  src/vdb_serialize.cpp
  src/leaf_blosc.cpp
  src/displace.cpp
  src/tiles.cpp
  src/velocity.cpp
  src/run.cpp
)
add_library(voxnoise::volumes ALIAS voxnoise_volumes)
# The leaf loops of density.cpp call sqrt: without errno (no value changes, sqrt is exact either
# way) GCC can vectorise them.
set_source_files_properties(src/density.cpp PROPERTIES COMPILE_OPTIONS "-fno-math-errno")
target_include_directories(voxnoise_volumes PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(voxnoise_volumes
  PUBLIC voxnoise::noise voxnoise::io
  PRIVATE OpenVDB::openvdb OpenEXR::OpenEXR TBB::tbb nlohmann_json::nlohmann_json ${BLOSC_LIBRARY} voxnoise::warnings)
target_include_directories(voxnoise_volumes SYSTEM PRIVATE ${BLOSC_INCLUDE_DIR})
# The fast writing back-end, one option for all of it: the project's own .vdb serialiser
# (vdb_serialize.cpp), its Blosc frame around LZ4's fastReset compressor (leaf_blosc.cpp), leaves
# streamed to the file during the fill and direct (O_DIRECT) writes (frame_writer.cpp). Each writes
# the bytes OpenVDB 10.0, Blosc 1.21.3 and LZ4 1.9.4 write, so it is compiled only where those
# versions are found (LZ4 as the static library, which alone exports fastReset); each also checks
# the libraries it runs with. OFF, or other versions: io::File writes every file, Blosc compresses
# every leaf, nothing is streamed. VOXNOISE_FAST_IO_BUILT says which the build has (tests expect it).
option(VOXNOISE_FAST_IO "Compile the fast writing back-end where OpenVDB 10.0, Blosc 1.21.3 and LZ4 1.9.4 (liblz4.a) are found" ON)
set(_blosc_version "")
if(BLOSC_INCLUDE_DIR AND EXISTS "${BLOSC_INCLUDE_DIR}/blosc.h")
  file(STRINGS "${BLOSC_INCLUDE_DIR}/blosc.h" _line REGEX "^#define BLOSC_VERSION_STRING")
  string(REGEX REPLACE ".*\"([^\"]*)\".*" "\\1" _blosc_version "${_line}")
endif()
set(_lz4_version "")
if(LZ4_INCLUDE_DIR AND EXISTS "${LZ4_INCLUDE_DIR}/lz4.h")
  foreach(_part MAJOR MINOR RELEASE)
    file(STRINGS "${LZ4_INCLUDE_DIR}/lz4.h" _line REGEX "^#define LZ4_VERSION_${_part} ")
    string(REGEX REPLACE "^#define LZ4_VERSION_${_part} +([0-9]+).*" "\\1" _v "${_line}")
    list(APPEND _lz4_version "${_v}")
  endforeach()
  string(REPLACE ";" "." _lz4_version "${_lz4_version}")
endif()
set(_found "OpenVDB ${OpenVDB_VERSION}, Blosc ${_blosc_version}, LZ4 ${_lz4_version}")
if(NOT LZ4_STATIC_LIBRARY)
  string(APPEND _found " (no liblz4.a)")
endif()
set(VOXNOISE_FAST_IO_BUILT OFF)
if(NOT VOXNOISE_FAST_IO)
  message(STATUS "voxnoise: the fast writing back-end is off (VOXNOISE_FAST_IO=OFF): io::File writes every file")
elseif(OpenVDB_VERSION MATCHES "^10\\.0(\\.|$)" AND _blosc_version STREQUAL "1.21.3" AND _lz4_version STREQUAL "1.9.4"
       AND LZ4_STATIC_LIBRARY)
  set(VOXNOISE_FAST_IO_BUILT ON)
  message(STATUS "voxnoise: the fast writing back-end is on (${_found})")
else()
  message(STATUS "voxnoise: the fast writing back-end is off: found ${_found}; it is verified on OpenVDB 10.0, "
                 "Blosc 1.21.3 and LZ4 1.9.4 with liblz4.a (Debian 12). io::File writes every file")
endif()
set(VOXNOISE_FAST_IO_BUILT ${VOXNOISE_FAST_IO_BUILT} CACHE INTERNAL "whether the fast writing back-end is compiled")
if(VOXNOISE_FAST_IO_BUILT)
  target_compile_definitions(voxnoise_volumes PRIVATE VOXNOISE_FAST_IO=1)
  target_include_directories(voxnoise_volumes SYSTEM PRIVATE ${LZ4_INCLUDE_DIR})
  target_link_libraries(voxnoise_volumes PRIVATE ${LZ4_STATIC_LIBRARY})
else()
  target_compile_definitions(voxnoise_volumes PRIVATE VOXNOISE_FAST_IO=0)
endif()
