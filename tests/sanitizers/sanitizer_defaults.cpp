/// @file sanitizer_defaults.cpp  The sanitizers' run-time options, compiled into every executable of a sanitizer build.
// cmake/VoxnoiseSanitize.cmake adds this file to each executable when VOXNOISE_SANITIZE is set. The
// runtimes call these hooks before reading ASAN_OPTIONS / LSAN_OPTIONS / UBSAN_OPTIONS, which still
// override them: so `voxnoise` started by a test through a shell, by Slurm or by Blender's Python
// runs with the same options and suppressions as one started by ctest.

#ifndef VOXNOISE_SANITIZER_DIR
#error "VOXNOISE_SANITIZER_DIR (the folder of the suppression files) is set by cmake/VoxnoiseSanitize.cmake"
#endif

extern "C" {

// Visible and not instrumented: the runtime calls these before it is fully set up.
#define VOXNOISE_SANITIZER_HOOK __attribute__((visibility("default"), used, no_sanitize("address", "undefined")))

VOXNOISE_SANITIZER_HOOK const char* __asan_default_options()
{
    // abort_on_error=1: a report ends the program by SIGABRT (no core: disable_coredump is the
    // default), not by exit 1, which the robustness tests accept as "failed cleanly on bad input".
    // allocator_may_return_null=1: a huge malloc returns NULL as glibc's does. (A huge new still
    // aborts with a report where glibc would throw bad_alloc: sizes read from files are checked first.)
    return "detect_leaks=1:check_initialization_order=1:"
           "abort_on_error=1:allocator_may_return_null=1";
}

VOXNOISE_SANITIZER_HOOK const char* __lsan_default_options()
{
    return "suppressions=" VOXNOISE_SANITIZER_DIR "/lsan.supp:print_suppressions=0";
}

VOXNOISE_SANITIZER_HOOK const char* __ubsan_default_options()
{
    return "print_stacktrace=1:halt_on_error=1:abort_on_error=1:suppressions=" VOXNOISE_SANITIZER_DIR "/ubsan.supp";
}

}  // extern "C"
