# The cloud files in Blender 3.4 itself (Debian's `blender`): check_import.py makes a 3-frame cloud
# with `voxnoise cloud`, imports it with Blender's OpenVDB import and renders it with Cycles.
find_program(VOXNOISE_BLENDER blender)
voxnoise_require(VOXNOISE_BLENDER "Blender (the .vdb import check of tests/blender)" blender VOXNOISE_TEST_BLENDER)
add_test(NAME blender.ImportsTheCloudSequence
  COMMAND ${VOXNOISE_BLENDER} -b --factory-startup --python-exit-code 1
          --python ${CMAKE_CURRENT_SOURCE_DIR}/check_import.py -- $<TARGET_FILE:voxnoise> ${CMAKE_CURRENT_BINARY_DIR}/work)
set_tests_properties(blender.ImportsTheCloudSequence PROPERTIES LABELS volumes TIMEOUT 300
  FAIL_REGULAR_EXPRESSION "FAIL |Traceback")
# The velocity grid (volumes/velocity.h) as the volume's velocity, and a motion-blurred Cycles frame.
add_test(NAME blender.VelocityGridBlursTheCloud
  COMMAND ${VOXNOISE_BLENDER} -b --factory-startup --python-exit-code 1
          --python ${CMAKE_CURRENT_SOURCE_DIR}/check_velocity.py -- $<TARGET_FILE:voxnoise> ${CMAKE_CURRENT_BINARY_DIR}/work_velocity)
set_tests_properties(blender.VelocityGridBlursTheCloud PROPERTIES LABELS volumes TIMEOUT 300
  FAIL_REGULAR_EXPRESSION "FAIL |Traceback")
# `voxnoise render --engine cycles` (tools/render/cycles.cpp) through the same Blender.
add_test(NAME blender.CyclesRendersTheCloudLitBySun
  COMMAND ${VOXNOISE_BLENDER} -b --factory-startup --python-exit-code 1
          --python ${CMAKE_CURRENT_SOURCE_DIR}/check_cycles.py -- $<TARGET_FILE:voxnoise> ${CMAKE_CURRENT_BINARY_DIR}/work_cycles)
set_tests_properties(blender.CyclesRendersTheCloudLitBySun PROPERTIES LABELS render TIMEOUT 300
  FAIL_REGULAR_EXPRESSION "FAIL |Traceback")

# Displacement of Blender's own Suzanne.  The fixture exports it (OBJ and PLY with
# Blender's default options, and STL); test_suzanne checks the displaced files for cracks and
# structure (GoogleTest); check_displace.py re-imports them in Blender.  `displace` is in
# voxnoise-render: without the renderer there is nothing to test.
if(TARGET voxnoise-render)
set(VOXNOISE_SUZANNE_DIR ${CMAKE_CURRENT_BINARY_DIR}/suzanne)
add_test(NAME blender.ExportSuzanne
  COMMAND ${VOXNOISE_BLENDER} -b --factory-startup --python-exit-code 1
          --python ${CMAKE_CURRENT_SOURCE_DIR}/export_suzanne.py -- ${VOXNOISE_SUZANNE_DIR})
set_tests_properties(blender.ExportSuzanne PROPERTIES LABELS tools TIMEOUT 120 FIXTURES_SETUP suzanne
  FAIL_REGULAR_EXPRESSION "Traceback")
voxnoise_add_test(test_suzanne LABEL tools SOURCES test_suzanne.cpp LIBS voxnoise::io
  PROPERTIES FIXTURES_REQUIRED suzanne ENVIRONMENT VOXNOISE_SUZANNE_DIR=${VOXNOISE_SUZANNE_DIR})
add_test(NAME blender.ReimportsDisplacedSuzanne
  COMMAND ${VOXNOISE_BLENDER} -b --factory-startup --python-exit-code 1
          --python ${CMAKE_CURRENT_SOURCE_DIR}/check_displace.py -- $<TARGET_FILE:voxnoise> ${VOXNOISE_SUZANNE_DIR}
          ${CMAKE_CURRENT_BINARY_DIR}/displaced)
set_tests_properties(blender.ReimportsDisplacedSuzanne PROPERTIES LABELS tools TIMEOUT 300 FIXTURES_REQUIRED suzanne
  FAIL_REGULAR_EXPRESSION "FAIL |Traceback")
endif()
