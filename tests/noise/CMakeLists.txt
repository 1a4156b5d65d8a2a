voxnoise_add_test(test_noise LABEL noise
  SOURCES test_modified.cpp
  LIBS voxnoise::noise)
