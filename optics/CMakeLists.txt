# glint::optics — the leaf: emitter/receiver characteristics, BRDFs with sampling,
# the ideal models of 000 eq. 1/2, RNG and sampling helpers, the plugin opener (dlopen).
# Depends on Eigen only.
add_library(glint_optics
  src/emitter.cpp
  src/receiver.cpp
  src/brdf.cpp
  src/measured.cpp
  src/error.cpp
  src/noise.cpp
  src/ideal.cpp
  src/pattern.cpp
  src/plugin.cpp
  src/sobol.cpp
  src/special.cpp)
add_library(glint::optics ALIAS glint_optics)
target_include_directories(glint_optics PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
target_include_directories(glint_optics SYSTEM PUBLIC $<BUILD_INTERFACE:${PCG_INCLUDE_DIR}>)
target_link_libraries(glint_optics PUBLIC Eigen3::Eigen PRIVATE ${CMAKE_DL_LIBS} glint_warnings)
