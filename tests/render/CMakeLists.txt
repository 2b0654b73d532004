glint_add_test(test_render
  SOURCES test_image.cpp test_plot.cpp test_snapshot.cpp
  LIBS glint::render glint::scenes)
target_compile_definitions(test_render PRIVATE GLINT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
