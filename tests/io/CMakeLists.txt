# io/ tests: the mesh reader and writer (label io), and the damaged-mesh corpus through the real
# command lines (labels io and robust; it needs voxnoise-render and voxnoise-gpu).
voxnoise_add_test(test_io LABEL io
  SOURCES test_mesh.cpp
  LIBS voxnoise::io)
if(TARGET voxnoise-render AND TARGET voxnoise-gpu)
  add_executable(test_io_robust test_mesh_corpus.cpp)
  target_link_libraries(test_io_robust PRIVATE voxnoise::io GTest::gtest GTest::gtest_main voxnoise::warnings)
  target_compile_definitions(test_io_robust PRIVATE VOXNOISE_EXE="$<TARGET_FILE:voxnoise>")
  target_include_directories(test_io_robust PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../common)
  add_dependencies(test_io_robust voxnoise voxnoise-render voxnoise-gpu)
  # Two labels, which gtest_discover_tests cannot pass (it splits the list): the tests are found
  # in the source at configure time instead.
  gtest_add_tests(TARGET test_io_robust SOURCES test_mesh_corpus.cpp TEST_LIST corpus_tests)
  set_tests_properties(${corpus_tests} PROPERTIES LABELS "io;robust" TIMEOUT 600)
endif()
