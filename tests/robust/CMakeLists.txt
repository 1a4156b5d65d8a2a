# tests/robust: the I/O layer (io/atomic_file.h, io/image.h) and every writer under fault injection.
# Registered with add_test rather than voxnoise_add_test: gtest_discover_tests passes one label
# only, and these carry two or three (module, robust, fault) so that `ctest -L fault` runs them alone.
find_package(PNG REQUIRED)

function(voxnoise_robust_executable name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE GTest::gtest GTest::gtest_main voxnoise::warnings)
  target_compile_definitions(${name} PRIVATE VOXNOISE_EXE="$<TARGET_FILE:voxnoise>")
  add_dependencies(${name} voxnoise)
endfunction()

voxnoise_robust_executable(test_atomic_file test_atomic_file.cpp test_folder.cpp test_image.cpp)
target_link_libraries(test_atomic_file PRIVATE voxnoise::io PNG::PNG)
add_test(NAME robust.atomic_file COMMAND test_atomic_file)
set_tests_properties(robust.atomic_file PROPERTIES LABELS "io;robust" TIMEOUT 120)

# Runs every writing command twice (file size limit, read-only folder), in 4 shards for ctest -j.
voxnoise_robust_executable(test_fault_injection test_fault_injection.cpp)
# The VTK and GPU commands are tried where this build has them.
if(TARGET voxnoise-render)
  add_dependencies(test_fault_injection voxnoise-render)
  target_compile_definitions(test_fault_injection PRIVATE VOXNOISE_HAVE_RENDER=1)
endif()
if(TARGET voxnoise-gpu)
  add_dependencies(test_fault_injection voxnoise-gpu)
  target_compile_definitions(test_fault_injection PRIVATE VOXNOISE_HAVE_GPU=1)
endif()
foreach(shard RANGE 3)
  add_test(NAME robust.fault_injection.${shard} COMMAND test_fault_injection)
  set_tests_properties(robust.fault_injection.${shard} PROPERTIES LABELS "tools;robust;fault" TIMEOUT 900
                       ENVIRONMENT "GTEST_TOTAL_SHARDS=4;GTEST_SHARD_INDEX=${shard}")
endforeach()
