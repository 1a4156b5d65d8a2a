# The scene key table of docs/SCENES.md is the output of `voxnoise cloud --scene-reference`, pasted
# between two marker lines. This script runs the command and fails, naming the first line that
# differs, when the pasted table is not its output byte for byte.
#
#   cmake -DVOXNOISE=build/tools/voxnoise -DDOC=docs/SCENES.md -P tests/tools/check_scene_reference.cmake
#   ... -DUPDATE=ON ...   writes the command's table between the markers instead of comparing
#
# Registered as the ctest `tools.docs_scene_reference` (label tools).

cmake_minimum_required(VERSION 3.22)

set(kBegin "<!-- scene-reference: begin")
set(kEnd "<!-- scene-reference: end -->")

if(NOT VOXNOISE OR NOT DOC)
  message(FATAL_ERROR "usage: cmake -DVOXNOISE=<voxnoise> -DDOC=<docs/SCENES.md> [-DUPDATE=ON] -P check_scene_reference.cmake")
endif()

execute_process(COMMAND "${VOXNOISE}" cloud --scene-reference
  OUTPUT_VARIABLE reference ERROR_VARIABLE err RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "${VOXNOISE} cloud --scene-reference exited ${rc}: ${err}")
endif()
if(reference STREQUAL "")
  message(FATAL_ERROR "${VOXNOISE} cloud --scene-reference printed nothing")
endif()

file(READ "${DOC}" doc)
string(FIND "${doc}" "${kBegin}" begin)
string(FIND "${doc}" "${kEnd}" end)
if(begin LESS 0 OR end LESS 0)
  message(FATAL_ERROR "${DOC}: the marker lines '${kBegin} ... -->' and '${kEnd}' are missing")
endif()
# The table starts on the line after the begin marker and ends right before the end marker.
string(SUBSTRING "${doc}" ${begin} -1 fromBegin)
string(FIND "${fromBegin}" "\n" eol)
math(EXPR tableStart "${begin} + ${eol} + 1")
if(end LESS tableStart)
  message(FATAL_ERROR "${DOC}: the end marker comes before the begin marker's line ends")
endif()
math(EXPR tableLength "${end} - ${tableStart}")
string(SUBSTRING "${doc}" ${tableStart} ${tableLength} table)

if(UPDATE)
  string(SUBSTRING "${doc}" 0 ${tableStart} head)
  string(SUBSTRING "${doc}" ${end} -1 tail)
  file(WRITE "${DOC}" "${head}${reference}${tail}")
  message(STATUS "${DOC}: the scene key table written from ${VOXNOISE} cloud --scene-reference")
  return()
endif()

if(table STREQUAL reference)
  return()
endif()

# Name the first line that differs (lines are cut at "\n" with string(FIND): the table holds
# brackets and semicolons, which CMake lists would mangle).
set(line 1)
set(a "${table}")
set(b "${reference}")
while(TRUE)
  string(FIND "${a}" "\n" ea)
  string(FIND "${b}" "\n" eb)
  if(ea LESS 0)
    set(la "${a}")
  else()
    string(SUBSTRING "${a}" 0 ${ea} la)
  endif()
  if(eb LESS 0)
    set(lb "${b}")
  else()
    string(SUBSTRING "${b}" 0 ${eb} lb)
  endif()
  if(NOT la STREQUAL lb OR ea LESS 0 OR eb LESS 0)
    break()
  endif()
  math(EXPR ea "${ea} + 1")
  math(EXPR eb "${eb} + 1")
  string(SUBSTRING "${a}" ${ea} -1 a)
  string(SUBSTRING "${b}" ${eb} -1 b)
  math(EXPR line "${line} + 1")
endwhile()
message(FATAL_ERROR "${DOC}: the scene key table differs from `voxnoise cloud --scene-reference` "
  "at line ${line} of the table:\n  docs:    ${la}\n  command: ${lb}\n"
  "Rerun this script with -DUPDATE=ON to paste the command's table.")
