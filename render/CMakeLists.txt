# glint::render — OSMesa snapshots and cairo plots (issue 6). Only this module links OSMesa.
add_library(glint_render src/image.cpp src/colormap.cpp src/label.cpp src/snapshot.cpp src/plot.cpp src/style.cpp)
add_library(glint::render ALIAS glint_render)
target_include_directories(glint_render PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
target_link_libraries(glint_render
  PUBLIC glint::scenes glint::optics
  PRIVATE PkgConfig::OSMESA PkgConfig::CAIRO PNG::PNG glint_warnings)
