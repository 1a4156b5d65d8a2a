# voxnoise_require(<found-var> <package> <option>): stop with the Debian package to install and the
# option that turns the feature off, instead of a CMake backtrace.
function(voxnoise_require found what package option)
  if(NOT ${found})
    message(FATAL_ERROR
      "VoxNoise: ${what} was not found.\n"
      "  Install it:      sudo apt-get install ${package}   (or run scripts/setup.sh)\n"
      "  Or build without: -D${option}=OFF")
  endif()
endfunction()
