voxnoise_add_test(test_tools_sample LABEL tools
  SOURCES test_sample_cli.cpp
  LIBS voxnoise::noise)
