# Warnings and floating-point rules as one INTERFACE target that every voxnoise target links.
add_library(voxnoise_warnings INTERFACE)
add_library(voxnoise::warnings ALIAS voxnoise_warnings)
target_compile_options(voxnoise_warnings INTERFACE
  $<$<CXX_COMPILER_ID:GNU,Clang>:-Wall -Wextra -Wpedantic -Wshadow=local -Wno-unused-parameter>)
# No FMA contraction and no fast-math anywhere: the scalar, SIMD and GPU paths must give the
# same bits for the same operation order (see README, "Bit-identical paths").
add_library(voxnoise_strict_fp INTERFACE)
add_library(voxnoise::strict_fp ALIAS voxnoise_strict_fp)
target_compile_options(voxnoise_strict_fp INTERFACE $<$<CXX_COMPILER_ID:GNU,Clang>:-ffp-contract=off -fno-fast-math>)
