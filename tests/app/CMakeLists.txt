glint_add_test(test_cli
  SOURCES test_cli.cpp test_identifiability_cli.cpp test_patterns_cli.cpp
  LIBS nlohmann_json::nlohmann_json Eigen3::Eigen)
target_compile_definitions(test_cli PRIVATE GLINT_EXE="$<TARGET_FILE:glint>" GLINT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(test_cli glint)

# Issue 8: the MPI sweeps give the same bytes as one process (needs OpenMPI's mpirun).
find_program(GLINT_MPIEXEC NAMES mpirun mpiexec)
if(GLINT_WITH_MPI AND MPI_C_FOUND AND GLINT_MPIEXEC)
  add_test(NAME Mpi.TwoRanksGiveTheSameBytes
           COMMAND ${PROJECT_SOURCE_DIR}/tests/app/mpi_same_bytes.sh $<TARGET_FILE:glint> ${GLINT_MPIEXEC} ${PROJECT_SOURCE_DIR})
  # OpenMPI's dlopen'ed components keep allocations until exit that LeakSanitizer cannot
  # attribute (their modules are unloaded: "<unknown module>"), so the sanitized suite checks
  # this test for memory errors and undefined behaviour but not for leaks.
  set_tests_properties(Mpi.TwoRanksGiveTheSameBytes PROPERTIES TIMEOUT 600
                       ENVIRONMENT "ASAN_OPTIONS=detect_leaks=0:halt_on_error=1")
endif()

glint_add_test(test_errors SOURCES test_errors.cpp LIBS)
target_compile_definitions(test_errors PRIVATE GLINT_EXE="$<TARGET_FILE:glint>" GLINT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(test_errors glint)

# Issue 6: pictures through the command line (reads the PNGs with glint::render).
glint_add_test(test_pictures SOURCES test_pictures.cpp LIBS glint::render)
target_compile_definitions(test_pictures PRIVATE GLINT_EXE="$<TARGET_FILE:glint>" GLINT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(test_pictures glint)

# Issue 6: the report opens in headless Chromium with every image loaded (scripts install
# Debian's chromium; the test fails, not skips, without it).
add_test(NAME Report.OpensInHeadlessChromium
         COMMAND ${PROJECT_SOURCE_DIR}/tests/app/report_chromium.sh $<TARGET_FILE:glint> ${PROJECT_SOURCE_DIR})
set_tests_properties(Report.OpensInHeadlessChromium PROPERTIES TIMEOUT 600)

# Plots as SVG (parsed as XML, text as <text>) and PDF (poppler's pdfinfo and pdffonts, which
# scripts/setup.sh installs); unknown extensions are input errors.
add_test(NAME Plot.SvgAndPdfForEveryPlotCommand
         COMMAND ${PROJECT_SOURCE_DIR}/tests/app/vector_plots.sh $<TARGET_FILE:glint> ${PROJECT_SOURCE_DIR})
set_tests_properties(Plot.SvgAndPdfForEveryPlotCommand PROPERTIES TIMEOUT 600)

# The outputs of every command on the shipped scenes are the bytes the command line wrote
# before the studies moved into glint::studies (tests/data/cli-outputs.sha256).
add_test(NAME Cli.OutputsAreTheRecordedBytes
         COMMAND ${PROJECT_SOURCE_DIR}/tests/app/cli_same_outputs.sh $<TARGET_FILE:glint> ${PROJECT_SOURCE_DIR})
set_tests_properties(Cli.OutputsAreTheRecordedBytes PROPERTIES TIMEOUT 900)
add_test(NAME Report.OpensInHeadlessChromiumWithSvgFigures
         COMMAND ${CMAKE_COMMAND} -E env GLINT_REPORT_FIGURES=svg ${PROJECT_SOURCE_DIR}/tests/app/report_chromium.sh $<TARGET_FILE:glint> ${PROJECT_SOURCE_DIR})
set_tests_properties(Report.OpensInHeadlessChromiumWithSvgFigures PROPERTIES TIMEOUT 600)

# OSMesa (with LLVM) and assimp are mapped only by the commands that use them (their plugins).
add_test(NAME Cli.HeavyLibrariesLoadOnlyWhenUsed
         COMMAND ${PROJECT_SOURCE_DIR}/tests/app/plugins_loaded.sh $<TARGET_FILE:glint> ${PROJECT_SOURCE_DIR})
set_tests_properties(Cli.HeavyLibrariesLoadOnlyWhenUsed PROPERTIES TIMEOUT 300)
