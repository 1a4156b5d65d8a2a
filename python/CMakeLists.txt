# python/: the `voxnoise` Python module (pybind11) over the library, and the Blender add-on zip.
# The system interpreter, never a pyenv shim: Debian's Blender 3.4 runs /usr/bin/python3's 3.11
# and imports from its dist-packages, so one module built for it serves a terminal and Blender.
if(NOT VOXNOISE_SANITIZE STREQUAL "")
  # An ASan-instrumented extension cannot load into an uninstrumented python3 (the runtime must
  # come first); CMakePresets.json's asan and fuzz presets turn the module off, and so does this.
  message(STATUS "VoxNoise: no Python module in a sanitizer build (VOXNOISE_SANITIZE=${VOXNOISE_SANITIZE})")
  return()
endif()
if(NOT Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3)
endif()
find_package(Python3 COMPONENTS Interpreter Development.Module)
find_package(pybind11 CONFIG QUIET)
if(NOT Python3_FOUND OR NOT pybind11_FOUND)
  message(STATUS "VoxNoise: no Python module (install python3-dev python3-pybind11 pybind11-dev, scripts/setup.sh)")
  return()
endif()

set(_pkg ${CMAKE_CURRENT_BINARY_DIR}/voxnoise)  # PYTHONPATH=build/python imports it
# NO_EXTRAS: no link-time optimisation, so the noise kernels are the ones the library compiled and tested.
pybind11_add_module(voxnoise_python MODULE NO_EXTRAS src/module.cpp src/points.cpp)
# The noise options go through the checks `voxnoise sample` uses (noise/options.h), and cloud()
# through the frame-run service of `voxnoise cloud` (volumes/run.h): nothing of tools/ is linked.
target_link_libraries(voxnoise_python PRIVATE voxnoise::noise voxnoise::io voxnoise::warnings)
if(TARGET voxnoise::volumes)
  target_sources(voxnoise_python PRIVATE src/clouds.cpp)
  target_link_libraries(voxnoise_python PRIVATE voxnoise::volumes voxnoise::io)
  target_compile_definitions(voxnoise_python PRIVATE VOXNOISE_HAVE_VOLUMES=1)
endif()
set_target_properties(voxnoise_python PROPERTIES OUTPUT_NAME _voxnoise LIBRARY_OUTPUT_DIRECTORY ${_pkg})
add_custom_command(OUTPUT ${_pkg}/__init__.py
  COMMAND ${CMAKE_COMMAND} -E copy ${CMAKE_CURRENT_SOURCE_DIR}/voxnoise/__init__.py ${_pkg}/__init__.py
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/voxnoise/__init__.py)
add_custom_target(voxnoise_python_package ALL DEPENDS ${_pkg}/__init__.py)
add_dependencies(voxnoise_python voxnoise_python_package)

# cmake --install: where the system python3 imports from.  Its sysconfig gives Debian's
# /usr/local/lib/python3.11/dist-packages (FindPython's SITEARCH is the packages' /usr/lib/python3/
# dist-packages); taken relative to /usr/local, so the default prefix puts the package exactly
# there and any other prefix gets the same layout below itself.
execute_process(COMMAND ${Python3_EXECUTABLE} -c
  "import os, sysconfig; print(os.path.relpath(sysconfig.get_paths()['platlib'], '/usr/local'))"
  OUTPUT_VARIABLE _site OUTPUT_STRIP_TRAILING_WHITESPACE)
if(_site STREQUAL "" OR _site MATCHES "^\\.\\.")
  set(_site lib/python3/dist-packages)
endif()
set(VOXNOISE_PYTHON_INSTALL_DIR ${_site} CACHE STRING "Where cmake --install puts the voxnoise package (relative: below the prefix)")
install(TARGETS voxnoise_python LIBRARY DESTINATION ${VOXNOISE_PYTHON_INSTALL_DIR}/voxnoise)
install(FILES voxnoise/__init__.py DESTINATION ${VOXNOISE_PYTHON_INSTALL_DIR}/voxnoise)

# The Blender add-on as a zip for Edit > Preferences > Add-ons > Install (or the one-liner in the README).
set(VOXNOISE_BLENDER_ZIP ${CMAKE_CURRENT_BINARY_DIR}/voxnoise_blender.zip)
set(_addon_sources ${CMAKE_CURRENT_SOURCE_DIR}/blender/voxnoise_blender/__init__.py)
add_custom_command(OUTPUT ${VOXNOISE_BLENDER_ZIP}
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/blender/make_zip.py ${VOXNOISE_BLENDER_ZIP}
          ${CMAKE_CURRENT_SOURCE_DIR}/blender/voxnoise_blender ${PROJECT_SOURCE_DIR}/examples
  DEPENDS ${_addon_sources} ${CMAKE_CURRENT_SOURCE_DIR}/blender/make_zip.py
          ${PROJECT_SOURCE_DIR}/examples/cumulus.json ${PROJECT_SOURCE_DIR}/examples/stratus.json
          ${PROJECT_SOURCE_DIR}/examples/loop.json ${PROJECT_SOURCE_DIR}/examples/wispy.json
  COMMENT "Blender add-on zip")
add_custom_target(voxnoise_blender_zip ALL DEPENDS ${VOXNOISE_BLENDER_ZIP})
# The installed zip is made again at install time with installed.json: this prefix's module folder
# and executable, where the add-on looks when its preferences name none.
install(CODE "
  set(_prefix \"\${CMAKE_INSTALL_PREFIX}\")
  execute_process(COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/blender/make_zip.py
    \"\$ENV{DESTDIR}\${_prefix}/${CMAKE_INSTALL_DATADIR}/voxnoise/voxnoise_blender.zip\"
    ${CMAKE_CURRENT_SOURCE_DIR}/blender/voxnoise_blender ${PROJECT_SOURCE_DIR}/examples
    \"\${_prefix}/${VOXNOISE_PYTHON_INSTALL_DIR}\" \"\${_prefix}/${CMAKE_INSTALL_BINDIR}/voxnoise\"
    RESULT_VARIABLE _rc)
  if(NOT _rc EQUAL 0)
    message(FATAL_ERROR \"the Blender add-on zip could not be written\")
  endif()
  message(STATUS \"Installing: \$ENV{DESTDIR}\${_prefix}/${CMAKE_INSTALL_DATADIR}/voxnoise/voxnoise_blender.zip\")
  if(NOT _prefix STREQUAL \"/usr/local\")
    message(STATUS \"voxnoise Python module: PYTHONPATH=\${_prefix}/${VOXNOISE_PYTHON_INSTALL_DIR} python3 -c 'import voxnoise'\")
  endif()
")

if(VOXNOISE_BUILD_TESTS)
  add_subdirectory(${PROJECT_SOURCE_DIR}/tests/python ${PROJECT_BINARY_DIR}/tests/python)
endif()
