voxnoise_add_test(test_noise LABEL noise
  SOURCES
    test_lattice.cpp
    test_hash.cpp
    test_modified.cpp
    test_batch.cpp
    test_value.cpp
    test_perlin.cpp
    test_noise.cpp
    test_fractal.cpp
    test_derivative.cpp
  LIBS voxnoise::noise)
