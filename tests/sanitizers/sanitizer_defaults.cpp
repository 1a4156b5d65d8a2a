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
#ifdef VOXNOISE_SANITIZER_NO_LEAKS
    // voxnoise-render (VTK, Mesa's libGL under Xvfb): the leaks LeakSanitizer finds at its exit are
    // allocations of the GL driver and VTK whose stacks its fast unwinder cannot walk (the frames
    // end inside system libraries built without frame pointers), so no suppression can name them.
    // Memory errors and UB are still reported and abort; leaks of our code are checked in the other
    // executables, which run the same readers and writers (io/, volumes/).
    return "detect_leaks=0:check_initialization_order=1:"
           "abort_on_error=1:allocator_may_return_null=1";
#else
    return "detect_leaks=1:check_initialization_order=1:"
           "abort_on_error=1:allocator_may_return_null=1";
#endif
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
