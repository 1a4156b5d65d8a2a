# GPU tests: OSMesa is software (llvmpipe), so they run in CI like the others.
set(VOXNOISE_GPU_TEST_SOURCES test_context.cpp test_gpu_noise.cpp test_crosscheck.cpp test_link.cpp)
if(TARGET voxnoise::volumes)
  # `voxnoise crosscheck SCENE` reads scenes through volumes/.
  list(APPEND VOXNOISE_GPU_TEST_SOURCES test_crosscheck_scene.cpp)
endif()
voxnoise_add_test(test_gpu LABEL gpu
  SOURCES ${VOXNOISE_GPU_TEST_SOURCES}
  LIBS voxnoise::gpu voxnoise::noise)

# The measurement behind the tolerances (gpu/README.md); built, never run by ctest.
add_executable(gpu_tolerance_scan tolerance_scan.cpp)
target_link_libraries(gpu_tolerance_scan PRIVATE voxnoise::gpu voxnoise::noise voxnoise::warnings)
