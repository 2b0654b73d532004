glint_add_test(test_studies SOURCES test_studies.cpp LIBS glint::studies)
target_compile_definitions(test_studies PRIVATE GLINT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
glint_add_test(test_separate_parts SOURCES test_separate_parts.cpp LIBS glint::studies)
target_compile_definitions(test_separate_parts PRIVATE GLINT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
