find_package(GTest REQUIRED)
include(GoogleTest)

# voxnoise_add_test(<name> LABEL <label> SOURCES <files...> LIBS <targets...>)
# One executable per module's test folder, tests discovered individually, labelled by module.
function(voxnoise_add_test name)
  cmake_parse_arguments(T "" "LABEL" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest GTest::gtest_main voxnoise::warnings)
  target_compile_definitions(${name} PRIVATE
    VOXNOISE_EXE="$<TARGET_FILE:voxnoise>"
    VOXNOISE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  add_dependencies(${name} voxnoise)
  gtest_discover_tests(${name} PROPERTIES LABELS ${T_LABEL} DISCOVERY_TIMEOUT 60)
endfunction()

add_subdirectory(noise)
add_subdirectory(tools)
foreach(module volumes gpu)
  if(TARGET voxnoise::${module} AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/CMakeLists.txt)
    add_subdirectory(${module})
  endif()
endforeach()
if(TARGET voxnoise-render)
  add_subdirectory(render)
endif()
if(TARGET voxnoise::report)
  add_subdirectory(reports)
endif()
