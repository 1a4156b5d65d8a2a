# The cloud files in Blender 3.4 itself (Debian's `blender`): check_import.py makes a 3-frame cloud
# with `voxnoise cloud`, imports it with Blender's OpenVDB import and renders it with Cycles.
find_program(VOXNOISE_BLENDER blender)
voxnoise_require(VOXNOISE_BLENDER "Blender (the .vdb import check of tests/blender)" blender VOXNOISE_TEST_BLENDER)
add_test(NAME blender.ImportsTheCloudSequence
  COMMAND ${VOXNOISE_BLENDER} -b --factory-startup --python-exit-code 1
          --python ${CMAKE_CURRENT_SOURCE_DIR}/check_import.py -- $<TARGET_FILE:voxnoise> ${CMAKE_CURRENT_BINARY_DIR}/work)
set_tests_properties(blender.ImportsTheCloudSequence PROPERTIES LABELS volumes TIMEOUT 300
  FAIL_REGULAR_EXPRESSION "FAIL |Traceback")
# `voxnoise render --engine cycles` (tools/render/cycles.cpp) through the same Blender.
add_test(NAME blender.CyclesRendersTheCloudLitBySun
  COMMAND ${VOXNOISE_BLENDER} -b --factory-startup --python-exit-code 1
          --python ${CMAKE_CURRENT_SOURCE_DIR}/check_cycles.py -- $<TARGET_FILE:voxnoise> ${CMAKE_CURRENT_BINARY_DIR}/work_cycles)
set_tests_properties(blender.CyclesRendersTheCloudLitBySun PROPERTIES LABELS render TIMEOUT 300
  FAIL_REGULAR_EXPRESSION "FAIL |Traceback")
