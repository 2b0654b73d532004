# glint::studies — the science built from the modules, with typed results: the sweep runner
# (blocks, journal, MPI), simulate, the gap study, calibration, localisation over many
# positions, layout analysis and optimiser, the paper reproductions, pictures and report
# content. Nothing here parses argv; app/ and python/ call it.
add_library(glint_studies
  src/files.cpp
  src/parallel.cpp
  src/journal.cpp
  src/sweep.cpp
  src/array.cpp
  src/simulate.cpp
  src/gap.cpp
  src/gap_files.cpp
  src/calibrate.cpp
  src/localize.cpp
  src/layout.cpp
  src/layout_opt.cpp
  src/paper.cpp
  src/pictures.cpp
  src/report.cpp)
add_library(glint::studies ALIAS glint_studies)
target_include_directories(glint_studies PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
target_compile_definitions(glint_studies PRIVATE GLINT_VERSION="${PROJECT_VERSION}")
target_link_libraries(glint_studies
  PUBLIC glint::raytrace glint::localizer glint::render glint::scenes glint::optics
  PRIVATE TBB::tbb nlohmann_json::nlohmann_json OpenSSL::Crypto NLopt::nlopt glint_warnings)

# MPI sweeps (`mpirun -np K glint simulate|gap|calibrate`) when OpenMPI is found.
if(GLINT_WITH_MPI)
  if(MPI_C_FOUND)
    target_compile_definitions(glint_studies PRIVATE GLINT_HAVE_MPI=1)
    target_link_libraries(glint_studies PRIVATE MPI::MPI_C)
    message(STATUS "glint: MPI found (${MPI_C_LIBRARY_VERSION_STRING})")
  else()
    message(STATUS "glint: MPI not found; built without it")
  endif()
endif()
