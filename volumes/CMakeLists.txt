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
option(VOXNOISE_LEAF_BLOSC "Frame the leaves' Blosc bytes here around LZ4 (where Blosc 1.21.3 and LZ4 1.9.4 are found)" ON)
if(VOXNOISE_LEAF_BLOSC AND LZ4_INCLUDE_DIR AND LZ4_STATIC_LIBRARY)
  set_property(SOURCE src/leaf_blosc.cpp APPEND PROPERTY COMPILE_DEFINITIONS VOXNOISE_LEAF_BLOSC=1)
  target_include_directories(voxnoise_volumes SYSTEM PRIVATE ${LZ4_INCLUDE_DIR})
  target_link_libraries(voxnoise_volumes PRIVATE ${LZ4_STATIC_LIBRARY})
else()
  message(STATUS "voxnoise: LZ4's static library not found (liblz4-dev): leaves are compressed through Blosc")
endif()
# The project's own .vdb serialiser is compiled only for the OpenVDB it was verified against
# (vdb_serialize.h checks the version); OFF builds it out everywhere: io::File writes every file.
option(VOXNOISE_FAST_VDB_WRITER "Compile the fast .vdb writer (where OpenVDB is the verified 10.0)" ON)
if(NOT VOXNOISE_FAST_VDB_WRITER)
  target_compile_definitions(voxnoise_volumes PUBLIC VOXNOISE_FAST_VDB_WRITER=0)
endif()
