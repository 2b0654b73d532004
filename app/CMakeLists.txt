add_executable(glint
  main.cpp
  cmd_check.cpp
  cmd_simulate.cpp
  cmd_mesh.cpp
  cmd_localize.cpp
  cmd_paper.cpp
  cmd_bench.cpp
  cmd_gap.cpp
  cmd_calibrate.cpp
  study.cpp
  layout_opt.cpp
  parallel.cpp
  sweep_driver.cpp
  journal.cpp
  cmd_layout.cpp
  cmd_render.cpp
  cmd_plot.cpp
  cmd_report.cpp
  pictures.cpp
  npy.cpp
  common.cpp)
target_compile_definitions(glint PRIVATE GLINT_VERSION="${PROJECT_VERSION}")
target_link_libraries(glint PRIVATE
  glint::raytrace glint::scenes glint::localizer glint::render glint::optics
  CLI11::CLI11 nlohmann_json::nlohmann_json OpenSSL::Crypto TBB::tbb NLopt::nlopt glint_warnings)

# MPI (issue 8): `mpirun -np K glint simulate|gap|calibrate` when OpenMPI is found.
if(GLINT_WITH_MPI)
  if(MPI_C_FOUND)
    target_compile_definitions(glint PRIVATE GLINT_HAVE_MPI=1)
    target_link_libraries(glint PRIVATE MPI::MPI_C)
    message(STATUS "glint: MPI found (${MPI_C_LIBRARY_VERSION_STRING})")
  else()
    message(STATUS "glint: MPI not found; built without it")
  endif()
endif()
