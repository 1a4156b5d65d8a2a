# grid_io.h, the one .vdb reader, on real files and on a damaged-file corpus through every reader
# command.  This folder exists for its labels: every test here is also `robust` (ctest -L robust),
# which gtest_discover_tests cannot add as a second label.  White-box: runIsolated (volumes/src/grid_read.h).
set_property(DIRECTORY PROPERTY LABELS robust)
voxnoise_add_test(test_grid_io LABEL volumes
  SOURCES ../test_grid_io.cpp
  LIBS voxnoise::volumes voxnoise::io OpenVDB::openvdb)
target_include_directories(test_grid_io PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/.. ${PROJECT_SOURCE_DIR}/volumes/src)
if(TARGET voxnoise-render)
  # voxnoise slice and render run voxnoise-render (VTK).
  target_compile_definitions(test_grid_io PRIVATE VOXNOISE_TEST_RENDER=1)
  add_dependencies(test_grid_io voxnoise-render)
endif()
