glint_add_test(test_cli
  SOURCES test_cli.cpp
  LIBS nlohmann_json::nlohmann_json)
target_compile_definitions(test_cli PRIVATE GLINT_EXE="$<TARGET_FILE:glint>" GLINT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(test_cli glint)
