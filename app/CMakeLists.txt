# The glint command line: flags, one call into glint::studies, messages and exit codes.
add_executable(glint
  main.cpp
  cli.cpp
  common.cpp
  cmd_check.cpp
  cmd_simulate.cpp
  cmd_mesh.cpp
  cmd_localize.cpp
  cmd_paper.cpp
  cmd_bench.cpp
  cmd_gap.cpp
  cmd_calibrate.cpp
  cmd_layout.cpp
  cmd_render.cpp
  cmd_plot.cpp
  cmd_report.cpp)
target_link_libraries(glint PRIVATE glint::studies CLI11::CLI11 glint_warnings)
# CLI11 is header-only and heavy: one precompiled header for the sources that define flags.
target_precompile_headers(glint PRIVATE <CLI/CLI.hpp>)
set_source_files_properties(common.cpp PROPERTIES SKIP_PRECOMPILE_HEADERS ON)
