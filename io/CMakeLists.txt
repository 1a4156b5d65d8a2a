# io/: every file the project reads or writes that is not an OpenVDB grid (target voxnoise::io):
# atomic output files, meshes, images.  No OpenVDB, no GL: volumes/, gpu/ and tools/ all use it.
# Assimp (meshes) and libpng (images) link no GL library (tests/gpu/test_link.cpp checks it).
find_package(assimp CONFIG QUIET)
voxnoise_require(assimp_FOUND "Assimp (mesh files)" libassimp-dev "the io module (always on)")
find_package(PNG QUIET)
voxnoise_require(PNG_FOUND "libpng (PNG images)" libpng-dev "the io module (always on)")
add_library(voxnoise_io STATIC
  src/atomic_file.cpp
  src/folder.cpp
  src/folder_lock.cpp
  src/image.cpp
  src/mesh.cpp
)
add_library(voxnoise::io ALIAS voxnoise_io)
target_include_directories(voxnoise_io PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(voxnoise_io PRIVATE assimp::assimp PNG::PNG voxnoise::warnings)
