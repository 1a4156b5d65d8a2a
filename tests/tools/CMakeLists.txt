voxnoise_add_test(test_tools_sample LABEL tools
  SOURCES test_sample_cli.cpp
  LIBS voxnoise::noise)

# Exit codes of every command and `sample` on hostile input, and damaged scene files
# through the real `voxnoise cloud`; labels tools and robust (ctest -L robust runs them alone).
# More than one ctest label for the tests a voxnoise_add_test target discovers: gtest_discover_tests
# passes one LABELS value only, so a file run after its own sets them all (TEST_INCLUDE_FILES run in order).
function(voxnoise_test_labels target)
  set(f ${CMAKE_CURRENT_BINARY_DIR}/${target}_labels.cmake)
  file(WRITE ${f} "if(${target}_TESTS)\n  set_tests_properties(\${${target}_TESTS} PROPERTIES LABELS \"${ARGN}\")\nendif()\n")
  set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES ${f})
endfunction()

set(_robust_defs)
set(_robust_deps voxnoise)
if(TARGET voxnoise::volumes)
  list(APPEND _robust_defs VOXNOISE_TEST_HAVE_VOLUMES=1)
endif()
if(TARGET voxnoise-gpu)
  list(APPEND _robust_defs VOXNOISE_TEST_HAVE_GPU=1 VOXNOISE_GPU_EXE="$<TARGET_FILE:voxnoise-gpu>")
  list(APPEND _robust_deps voxnoise-gpu)
endif()
if(TARGET voxnoise-render)
  list(APPEND _robust_defs VOXNOISE_TEST_HAVE_RENDER=1 VOXNOISE_RENDER_EXE="$<TARGET_FILE:voxnoise-render>")
  list(APPEND _robust_deps voxnoise-render)
endif()
voxnoise_add_test(test_tools_exit_codes LABEL tools
  SOURCES test_exit_codes.cpp)
target_compile_definitions(test_tools_exit_codes PRIVATE ${_robust_defs})
add_dependencies(test_tools_exit_codes ${_robust_deps})
voxnoise_test_labels(test_tools_exit_codes tools robust)
if(TARGET voxnoise::volumes)
  find_package(nlohmann_json REQUIRED)
  voxnoise_add_test(test_tools_scene_corpus LABEL tools
    SOURCES test_scene_corpus.cpp
    LIBS nlohmann_json::nlohmann_json)
  target_compile_definitions(test_tools_scene_corpus PRIVATE ${_robust_defs})
  voxnoise_test_labels(test_tools_scene_corpus tools robust)

  # The scene key table in docs/SCENES.md against `voxnoise cloud --scene-reference`, byte for byte.
  add_test(NAME tools.docs_scene_reference
    COMMAND ${CMAKE_COMMAND} -DVOXNOISE=$<TARGET_FILE:voxnoise> -DDOC=${PROJECT_SOURCE_DIR}/docs/SCENES.md
            -P ${CMAKE_CURRENT_SOURCE_DIR}/check_scene_reference.cmake)
  set_tests_properties(tools.docs_scene_reference PROPERTIES LABELS tools)
endif()
