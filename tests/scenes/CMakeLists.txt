glint_add_test(test_scenes
  SOURCES test_polyhedra.cpp test_shapes.cpp test_mesh_io.cpp test_parser.cpp test_surface.cpp
  LIBS glint::scenes)
target_compile_definitions(test_scenes PRIVATE GLINT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
