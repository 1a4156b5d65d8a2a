add_executable(voxnoise
  cli/main.cpp
  cli/commands.cpp
  cli/noise_options.cpp
  cli/cmd_sample.cpp
)
find_path(CLI11_INCLUDE_DIR CLI/CLI.hpp)
voxnoise_require(CLI11_INCLUDE_DIR "CLI11 (CLI/CLI.hpp)" libcli11-dev "the command line (always on)")
target_include_directories(voxnoise PRIVATE ${CLI11_INCLUDE_DIR} cli)
target_link_libraries(voxnoise PRIVATE voxnoise::noise voxnoise::warnings)
if(TARGET voxnoise::volumes)
  target_sources(voxnoise PRIVATE cli/cmd_cloud.cpp cli/cmd_info.cpp)
  target_link_libraries(voxnoise PRIVATE voxnoise::volumes)
  target_compile_definitions(voxnoise PRIVATE VOXNOISE_HAVE_VOLUMES=1)
endif()
if(TARGET voxnoise::gpu)
  target_sources(voxnoise PRIVATE cli/cmd_crosscheck.cpp)
  target_link_libraries(voxnoise PRIVATE voxnoise::gpu)
  target_compile_definitions(voxnoise PRIVATE VOXNOISE_HAVE_GPU=1)
endif()
if(VOXNOISE_BUILD_RENDER)
  add_subdirectory(render)
  target_sources(voxnoise PRIVATE cli/cmd_render.cpp)
  target_compile_definitions(voxnoise PRIVATE VOXNOISE_HAVE_RENDER=1)
  add_dependencies(voxnoise voxnoise-render)
endif()
install(TARGETS voxnoise RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
