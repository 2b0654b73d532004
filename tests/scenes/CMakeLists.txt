glint_add_test(test_scenes
  SOURCES test_polyhedra.cpp test_shapes.cpp test_mesh_io.cpp test_obj_reader.cpp test_parser.cpp test_surface.cpp test_toml_reader.cpp test_pose.cpp
  LIBS glint::scenes tomlplusplus::tomlplusplus)
target_compile_definitions(test_scenes PRIVATE GLINT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# test_toml_reader checks the parser's internal TOML reader.
target_include_directories(test_scenes PRIVATE ${PROJECT_SOURCE_DIR}/scenes/src)
