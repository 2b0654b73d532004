# glint::raytrace — Embree device/scene, Monte Carlo transport, sweeps and the
# measurement file writer. Only this module links Embree.
add_library(glint_raytrace
  src/launch.cpp
  src/sweep.cpp
  src/embree.cpp
  src/transport.cpp
  src/placed.cpp
  src/paths.cpp)
add_library(glint::raytrace ALIAS glint_raytrace)
target_include_directories(glint_raytrace PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
target_link_libraries(glint_raytrace
  PUBLIC glint::scenes glint::optics
  PRIVATE embree TBB::tbb glint_warnings)
# The tracer's per-sample calls into its own functions (the scene's queries, the sensors'
# patterns) bind within the library, so GCC may inline them: nobody interposes them.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  target_compile_options(glint_raytrace PRIVATE -fno-semantic-interposition)
endif()
