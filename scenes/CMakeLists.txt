# glint::scenes — scene files (toml++), shapes, mesh import/export (assimp stays here).
add_library(glint_scenes
  src/scene_desc.cpp
  src/scene_parser.cpp
  src/shapes.cpp
  src/polyhedra.cpp
  src/mesh_io.cpp
  src/build.cpp
  src/surface.cpp)
add_library(glint::scenes ALIAS glint_scenes)
target_include_directories(glint_scenes PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
target_compile_definitions(glint_scenes PRIVATE GLINT_ASSET_DIR="${GLINT_ASSET_DIR}")
target_link_libraries(glint_scenes
  PUBLIC glint::optics
  PRIVATE tomlplusplus::tomlplusplus assimp::assimp glint_warnings)
