find_path(CLI11_INCLUDE_DIR CLI/CLI.hpp)
voxnoise_require(CLI11_INCLUDE_DIR "CLI11 (CLI/CLI.hpp)" libcli11-dev "the command line (always on)")
# voxnoise_cli: the one command-line runner (command table, CLI11 setup, errors -> exit status) of
# voxnoise, voxnoise-gpu and voxnoise-render; and the `sample` input parser (a fuzz target reads it too).
add_library(voxnoise_cli STATIC cli/runner.cpp cli/sample_input.cpp)
add_library(voxnoise::cli ALIAS voxnoise_cli)
target_include_directories(voxnoise_cli PUBLIC ${CLI11_INCLUDE_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/cli)
target_link_libraries(voxnoise_cli PUBLIC voxnoise::io PRIVATE voxnoise::noise voxnoise::warnings)  # noise: debug.h

add_executable(voxnoise
  cli/main.cpp
  cli/noise_options.cpp
  cli/cmd_sample.cpp
  cli/forward.cpp
)
target_link_libraries(voxnoise PRIVATE voxnoise::cli voxnoise::noise voxnoise::warnings)
if(TARGET voxnoise::volumes)
  target_sources(voxnoise PRIVATE cli/cmd_cloud.cpp cli/cmd_info.cpp cli/cmd_merge.cpp cli/cmd_farm.cpp cli/cmd_displace.cpp)
  find_package(nlohmann_json REQUIRED)
  target_link_libraries(voxnoise PRIVATE voxnoise::volumes voxnoise::io nlohmann_json::nlohmann_json)
  target_compile_definitions(voxnoise PRIVATE VOXNOISE_HAVE_VOLUMES=1)
  voxnoise_use_tbbmalloc(voxnoise)  # cmake/VoxnoiseDependency.cmake says why
endif()
if(TARGET voxnoise::volumes AND VOXNOISE_BUILD_REPORTS)
  # tools/report: `voxnoise report accuracy|stability|figure`; a library so tests/reports runs the suite too.
  find_package(Imath CONFIG QUIET)
  voxnoise_require(Imath_FOUND "Imath (half floats)" libimath-dev VOXNOISE_BUILD_VOLUMES)
  find_package(Freetype QUIET)
  voxnoise_require(FREETYPE_FOUND "FreeType (the figure's labels)" libfreetype-dev VOXNOISE_BUILD_VOLUMES)
  add_library(voxnoise_report STATIC report/report_io.cpp report/accuracy.cpp report/stability.cpp
    report/figure.cpp report/label.cpp)
  add_library(voxnoise::report ALIAS voxnoise_report)
  target_compile_definitions(voxnoise PRIVATE VOXNOISE_HAVE_REPORT=1)
  target_include_directories(voxnoise_report PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(voxnoise_report PUBLIC voxnoise::noise voxnoise::volumes
    PRIVATE Imath::Imath Freetype::Freetype voxnoise::warnings)
  if(TARGET voxnoise::gpu)
    target_link_libraries(voxnoise_report PUBLIC voxnoise::gpu)
    target_compile_definitions(voxnoise_report PRIVATE VOXNOISE_HAVE_GPU=1)
  endif()
endif()
if(TARGET voxnoise::gpu)
  # voxnoise-gpu: the commands that link gpu/ (OSMesa, and with it libLLVM: about 0.1 s to load at
  # every start), so that voxnoise itself starts fast; voxnoise crosscheck / report run it.
  add_executable(voxnoise-gpu cli/gpu_main.cpp cli/noise_options.cpp cli/forward.cpp cli/cmd_crosscheck.cpp)
  target_link_libraries(voxnoise-gpu PRIVATE voxnoise::cli voxnoise::noise voxnoise::gpu voxnoise::warnings)
  target_compile_definitions(voxnoise-gpu PRIVATE VOXNOISE_GPU_EXE=1 VOXNOISE_HAVE_GPU=1)
  if(TARGET voxnoise::report)
    target_sources(voxnoise-gpu PRIVATE cli/cmd_report.cpp)
    target_link_libraries(voxnoise-gpu PRIVATE voxnoise::volumes voxnoise::report nlohmann_json::nlohmann_json)
    target_compile_definitions(voxnoise-gpu PRIVATE VOXNOISE_HAVE_VOLUMES=1)
  endif()
  target_compile_definitions(voxnoise PRIVATE VOXNOISE_HAVE_GPU=1)
  add_dependencies(voxnoise voxnoise-gpu)
  install(TARGETS voxnoise-gpu RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
elseif(TARGET voxnoise::report)
  target_sources(voxnoise PRIVATE cli/cmd_report.cpp)
  target_link_libraries(voxnoise PRIVATE voxnoise::report)
endif()
if(VOXNOISE_BUILD_RENDER)
  add_subdirectory(render)
  target_compile_definitions(voxnoise PRIVATE VOXNOISE_HAVE_RENDER=1)
  add_dependencies(voxnoise voxnoise-render)
endif()
install(TARGETS voxnoise RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
