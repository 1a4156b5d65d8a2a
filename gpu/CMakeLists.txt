# gpu/: OSMesa offscreen GL 4.5 core context, GLSL twins of noise/, vertex-texture displacement.
# Never links libGL: GL entry points come from a glad 2 loader generated at build time and fed by
# OSMesaGetProcAddress (see docs/ENVIRONMENT.md, "OSMesa", and gpu/README.md).

find_package(PkgConfig QUIET)
if(PkgConfig_FOUND)
  pkg_check_modules(PC_OSMESA QUIET osmesa)
endif()
find_path(OSMESA_INCLUDE_DIR GL/osmesa.h HINTS ${PC_OSMESA_INCLUDE_DIRS})
find_library(OSMESA_LIBRARY OSMesa HINTS ${PC_OSMESA_LIBRARY_DIRS})
if(OSMESA_INCLUDE_DIR AND OSMESA_LIBRARY)
  set(VOXNOISE_OSMESA_FOUND TRUE)
endif()
voxnoise_require(VOXNOISE_OSMESA_FOUND "OSMesa (GL/osmesa.h and libOSMesa)" libosmesa6-dev VOXNOISE_BUILD_GPU)

find_program(VOXNOISE_GLAD_EXECUTABLE glad)
voxnoise_require(VOXNOISE_GLAD_EXECUTABLE "glad 2, the GL loader generator" python3-glad VOXNOISE_BUILD_GPU)

# GLM: the camera matrices of render.cpp (header-only, private to this module).
find_path(GLM_INCLUDE_DIR glm/glm.hpp)
voxnoise_require(GLM_INCLUDE_DIR "GLM (glm/glm.hpp)" libglm-dev VOXNOISE_BUILD_GPU)

find_path(VOXNOISE_JSON_INCLUDE_DIR nlohmann/json.hpp)
voxnoise_require(VOXNOISE_JSON_INCLUDE_DIR "nlohmann/json.hpp" nlohmann-json3-dev VOXNOISE_BUILD_GPU)

# The loader: GL 4.5 core, no extensions, from the XML specs shipped with python3-glad
# (--reproducible: no download).
set(VOXNOISE_GLAD_DIR ${CMAKE_CURRENT_BINARY_DIR}/glad)
add_custom_command(
  OUTPUT ${VOXNOISE_GLAD_DIR}/src/gl.c ${VOXNOISE_GLAD_DIR}/include/glad/gl.h
  COMMAND ${VOXNOISE_GLAD_EXECUTABLE} --api gl:core=4.5 --extensions= --reproducible --quiet
          --out-path ${VOXNOISE_GLAD_DIR} c
  COMMENT "glad: generating the GL 4.5 core loader"
  VERBATIM)

# GLSL sources are kept as files beside the C++ and embedded at build time (named in error logs).
set(VOXNOISE_GPU_SHADERS
  ${CMAKE_CURRENT_SOURCE_DIR}/shaders/hash.glsl
  ${CMAKE_CURRENT_SOURCE_DIR}/shaders/lattice.glsl
  ${CMAKE_CURRENT_SOURCE_DIR}/shaders/modified.glsl
  ${CMAKE_CURRENT_SOURCE_DIR}/shaders/fractal.glsl
  ${CMAKE_CURRENT_SOURCE_DIR}/shaders/points.vert
  ${CMAKE_CURRENT_SOURCE_DIR}/shaders/points_grad.vert
  ${CMAKE_CURRENT_SOURCE_DIR}/shaders/displace.vert
  ${CMAKE_CURRENT_SOURCE_DIR}/shaders/render.vert
  ${CMAKE_CURRENT_SOURCE_DIR}/shaders/render.frag
)
set(VOXNOISE_GPU_EMBED ${CMAKE_CURRENT_BINARY_DIR}/embedded_shaders.cpp)
add_custom_command(
  OUTPUT ${VOXNOISE_GPU_EMBED}
  COMMAND ${CMAKE_COMMAND} -DOUT=${VOXNOISE_GPU_EMBED} "-DFILES=${VOXNOISE_GPU_SHADERS}"
          -DROOT=${PROJECT_SOURCE_DIR} -P ${CMAKE_CURRENT_SOURCE_DIR}/cmake/embed_shaders.cmake
  DEPENDS ${VOXNOISE_GPU_SHADERS} ${CMAKE_CURRENT_SOURCE_DIR}/cmake/embed_shaders.cmake
  COMMENT "Embedding the GLSL sources of gpu/shaders"
  VERBATIM)

add_library(voxnoise_gpu STATIC
  src/context.cpp
  src/shader.cpp
  src/gpu_noise.cpp
  src/mesh.cpp
  src/render.cpp
  src/crosscheck.cpp
  ${VOXNOISE_GPU_EMBED}
  ${VOXNOISE_GLAD_DIR}/src/gl.c
)
add_library(voxnoise::gpu ALIAS voxnoise_gpu)
target_include_directories(voxnoise_gpu
  PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<BUILD_INTERFACE:${VOXNOISE_GLAD_DIR}/include>
  PRIVATE ${OSMESA_INCLUDE_DIR} ${VOXNOISE_JSON_INCLUDE_DIR} ${GLM_INCLUDE_DIR})
# libOSMesa only: it links libglapi, never libGL (checked by tests/gpu, "NeverBothOSMesaAndGL").
target_link_libraries(voxnoise_gpu PUBLIC voxnoise::noise voxnoise::io ${OSMESA_LIBRARY} ${CMAKE_DL_LIBS}
                      PRIVATE voxnoise::warnings)
set_source_files_properties(${VOXNOISE_GLAD_DIR}/src/gl.c PROPERTIES COMPILE_OPTIONS "-w")
