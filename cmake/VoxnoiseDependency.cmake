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

# voxnoise_use_tbbmalloc(<target>): run the executable on oneTBB's scalable allocator in place of
# glibc malloc (the proxy library replaces malloc/free when it is loaded; nothing references it,
# hence --no-as-needed). The cloud frames allocate and free thousands of leaves and compression
# buffers on three threads, and glibc's arenas lock against each other: the default 48 frames take
# 12% less time (docs/PERFORMANCE.md). Package libtbbmalloc2 (scripts/setup.sh).
# Not under sanitizers: ASan must own malloc and free to see what they do.
function(voxnoise_use_tbbmalloc target)
  if(NOT VOXNOISE_SANITIZE STREQUAL "")
    return()
  endif()
  find_package(TBB REQUIRED COMPONENTS tbbmalloc_proxy)
  target_link_libraries(${target} PRIVATE "-Wl,--push-state,--no-as-needed" TBB::tbbmalloc_proxy "-Wl,--pop-state")
endfunction()
