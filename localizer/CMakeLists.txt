# glint::localizer — the localisers of the papers (issue 3). Depends on optics (and Eigen)
# only: never on scenes, raytrace or render, so it runs on a real sensor's measurements.
add_library(glint_localizer
  src/types.cpp
  src/triangle.cpp
  src/spheroid.cpp
  src/trilateration.cpp
  src/hanebeck.cpp
  src/hanebeck_classic.cpp
  src/hanebeck_set.cpp
  src/ml.cpp
  src/registry.cpp
  src/selig.cpp
  src/crlb.cpp
  src/identifiability.cpp
  src/measurement_file.cpp
  src/calibrated.cpp
  src/layout.cpp)
add_library(glint::localizer ALIAS glint_localizer)
target_include_directories(glint_localizer PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
target_link_libraries(glint_localizer PUBLIC glint::optics PRIVATE nlohmann_json::nlohmann_json glint_warnings)
