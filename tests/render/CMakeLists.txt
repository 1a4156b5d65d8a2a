find_package(VTK 9 REQUIRED COMPONENTS IOImage CommonCore CommonDataModel)
list(APPEND CMAKE_MODULE_PATH /usr/lib/x86_64-linux-gnu/cmake/OpenVDB)
find_package(OpenVDB REQUIRED)
find_package(OpenEXR REQUIRED CONFIG)
voxnoise_add_test(test_render LABEL render
  SOURCES test_render.cpp test_displace.cpp test_scene_render.cpp
  LIBS voxnoise::volumes OpenVDB::openvdb OpenEXR::OpenEXR ${VTK_LIBRARIES})
vtk_module_autoinit(TARGETS test_render MODULES ${VTK_LIBRARIES})
