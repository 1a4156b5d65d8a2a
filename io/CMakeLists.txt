# io/: every file the project reads or writes that is not an OpenVDB grid (target voxnoise::io):
# atomic output files, meshes, images.  No OpenVDB, no GL: volumes/, gpu/ and tools/ all use it.
add_library(voxnoise_io STATIC
  src/atomic_file.cpp
)
add_library(voxnoise::io ALIAS voxnoise_io)
target_include_directories(voxnoise_io PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(voxnoise_io PRIVATE voxnoise::warnings)
