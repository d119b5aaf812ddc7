# tests for output/
fracture_add_test(test_csv_series SOURCES test_csv_series.cpp LIBS fracture_output LABELS output)
