# The voxnoise Python module under pytest (Debian python3-pytest), against the real `voxnoise`
# executable: label python.  PYTHONPATH=build/python is how the README imports it from the build.
execute_process(COMMAND ${Python3_EXECUTABLE} -c "import pytest, numpy" RESULT_VARIABLE _pytest_rc OUTPUT_QUIET ERROR_QUIET)
if(_pytest_rc EQUAL 0)
  set(_pytest_ok TRUE)
endif()
voxnoise_require(_pytest_ok "pytest and NumPy for ${Python3_EXECUTABLE}" "python3-pytest python3-numpy" VOXNOISE_BUILD_PYTHON)
# A build without volumes/ (preset minimal) has no Scene or cloud: their tests are deselected, not skipped.
set(_select)
if(NOT TARGET voxnoise::volumes)
  set(_select -k "not scene and not cloud")
endif()
add_test(NAME python.module
  COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/test_module.py ${_select})
set_tests_properties(python.module PROPERTIES LABELS python TIMEOUT 300
  ENVIRONMENT "PYTHONDONTWRITEBYTECODE=1;PYTHONPATH=${PROJECT_BINARY_DIR}/python;VOXNOISE_EXE=$<TARGET_FILE:voxnoise>;VOXNOISE_SOURCE_DIR=${PROJECT_SOURCE_DIR};VOXNOISE_TEST_WORK=${CMAKE_CURRENT_BINARY_DIR}/work")

# The add-on in Debian's Blender 3.4, headless: installed from the zip the build makes into a user
# folder of the test's own (BLENDER_USER_* below, so nothing in $HOME changes), then the operator,
# the Volume object, its sequence and material, a replacing rerun, and one small Cycles render.
# VOXNOISE_SAVE_RENDER=FILE.png also saves a larger render (docs/images/blender_addon.png).
if(VOXNOISE_TEST_BLENDER AND TARGET voxnoise::volumes)
  find_program(VOXNOISE_BLENDER blender)
  voxnoise_require(VOXNOISE_BLENDER "Blender (the add-on test of tests/python)" blender VOXNOISE_TEST_BLENDER)
  set(_work ${CMAKE_CURRENT_BINARY_DIR}/blender_work)
  add_test(NAME python.blender_addon
    COMMAND ${CMAKE_COMMAND} -E env BLENDER_USER_SCRIPTS=${_work}/scripts BLENDER_USER_CONFIG=${_work}/config
            ${VOXNOISE_BLENDER} -b --factory-startup --python-exit-code 1
            --python ${CMAKE_CURRENT_SOURCE_DIR}/check_blender_addon.py --
            ${PROJECT_BINARY_DIR}/python/voxnoise_blender.zip ${PROJECT_BINARY_DIR}/python $<TARGET_FILE:voxnoise> ${_work})
  set_tests_properties(python.blender_addon PROPERTIES LABELS python TIMEOUT 300
    FAIL_REGULAR_EXPRESSION "FAIL |Traceback")
  # A prefix install (docs/PYTHON.md): the module by the printed PYTHONPATH line, the add-on from
  # the installed zip with empty preferences.
  set(_pwork ${CMAKE_CURRENT_BINARY_DIR}/prefix_work)
  add_test(NAME python.prefix_install
    COMMAND ${CMAKE_COMMAND} -E env BLENDER_USER_SCRIPTS=${_pwork}/scripts BLENDER_USER_CONFIG=${_pwork}/config
            ${VOXNOISE_BLENDER} -b --factory-startup --python-exit-code 1
            --python ${CMAKE_CURRENT_SOURCE_DIR}/check_prefix_install.py -- ${PROJECT_BINARY_DIR} ${_pwork})
  set_tests_properties(python.prefix_install PROPERTIES LABELS python TIMEOUT 300
    FAIL_REGULAR_EXPRESSION "FAIL |Traceback")
endif()
