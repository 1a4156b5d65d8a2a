voxnoise_add_test(test_noise LABEL noise
  SOURCES
    test_lattice.cpp
    test_hash.cpp
    test_modified.cpp
  LIBS voxnoise::noise)
