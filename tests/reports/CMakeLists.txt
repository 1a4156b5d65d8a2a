voxnoise_add_test(test_reports LABEL reports
  SOURCES test_stability.cpp test_accuracy.cpp test_report_cli.cpp test_figure.cpp
  LIBS voxnoise::report)
