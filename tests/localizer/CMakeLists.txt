glint_add_test(test_localizer
  SOURCES test_triangle.cpp test_lm.cpp test_methods.cpp test_measurement_file.cpp test_csv_row.cpp test_hanebeck_classic.cpp test_selig.cpp test_hanebeck_set.cpp test_calibrated.cpp test_layout.cpp test_identifiability.cpp
  LIBS glint::localizer)
target_include_directories(test_localizer PRIVATE ${PROJECT_SOURCE_DIR}/localizer/src)
