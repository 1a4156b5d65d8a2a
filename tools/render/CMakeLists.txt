if(NOT TARGET voxnoise::volumes)
  message(FATAL_ERROR "VoxNoise: VOXNOISE_BUILD_RENDER needs VOXNOISE_BUILD_VOLUMES=ON (displacement and VDB reading); turn both on or -DVOXNOISE_BUILD_RENDER=OFF")
endif()
# voxnoise-render: the only target that links VTK (and through it libGL). Never link OSMesa here.
# It reads grids through volumes/grid_io.h and does not link OpenVDB itself.
find_package(VTK 9 QUIET COMPONENTS
  CommonCore CommonDataModel FiltersCore IOImage IOGeometry IOPLY ImagingCore
  RenderingCore RenderingOpenGL2 RenderingVolume RenderingVolumeOpenGL2 RenderingFreeType InteractionStyle
  ChartsCore RenderingContext2D RenderingContextOpenGL2 ViewsContext2D)
voxnoise_require(VTK_FOUND "VTK 9 (rendering)" libvtk9-dev VOXNOISE_BUILD_RENDER)
find_package(OpenEXR QUIET CONFIG)
voxnoise_require(OpenEXR_FOUND "OpenEXR" libopenexr-dev VOXNOISE_BUILD_RENDER)

add_executable(voxnoise-render
  render_main.cpp
  headless.cpp
  slice.cpp
  scene_render.cpp
  vdb_to_image.cpp
  plot.cpp
  cycles.cpp
)
target_link_libraries(voxnoise-render PRIVATE voxnoise::cli voxnoise::volumes voxnoise::io voxnoise::noise OpenEXR::OpenEXR ${VTK_LIBRARIES}
  voxnoise::warnings)
vtk_module_autoinit(TARGETS voxnoise-render MODULES ${VTK_LIBRARIES})
# Next to voxnoise, which runs it for `voxnoise render` and `voxnoise slice`.
set_target_properties(voxnoise-render PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/tools)
install(TARGETS voxnoise-render RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
