find_path(GLM_INCLUDE_DIR glm/glm.hpp)
voxnoise_require(GLM_INCLUDE_DIR "GLM (glm/glm.hpp)" libglm-dev "the noise module (always on)")

add_library(voxnoise_noise STATIC
  src/noise.cpp
  src/perlin.cpp
  src/fractal.cpp
  src/batch.cpp
)
add_library(voxnoise::noise ALIAS voxnoise_noise)
target_include_directories(voxnoise_noise PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> ${GLM_INCLUDE_DIR})
target_link_libraries(voxnoise_noise PUBLIC voxnoise::strict_fp PRIVATE voxnoise::warnings)
configure_file(version.h.in ${CMAKE_CURRENT_BINARY_DIR}/include/voxnoise/version.h @ONLY)
target_include_directories(voxnoise_noise PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}/include>)
