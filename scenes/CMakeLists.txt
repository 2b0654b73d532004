# glint::scenes — scene files (toml++), shapes, mesh import/export. assimp is linked only by
# the plugin libglint_scenes_assimp.so, opened with dlopen when a mesh file is read or written
# (src/assimp_io.h): scenes without meshes start without mapping assimp.
add_library(glint_scenes_assimp MODULE src/assimp_plugin.cpp src/obj_reader.cpp)
set_target_properties(glint_scenes_assimp PROPERTIES PREFIX "lib" LIBRARY_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(glint_scenes_assimp PRIVATE assimp::assimp glint_warnings)

add_library(glint_scenes
  src/scene_desc.cpp
  src/scene_parser.cpp
  src/material_parser.cpp
  src/overrides.cpp
  src/scene_writer.cpp
  src/pose.cpp
  src/shapes.cpp
  src/polyhedra.cpp
  src/mesh_io.cpp
  src/build.cpp
  src/overlap.cpp
  src/shape.cpp
  src/surface.cpp)
add_library(glint::scenes ALIAS glint_scenes)
target_include_directories(glint_scenes PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
add_dependencies(glint_scenes glint_scenes_assimp)
target_compile_definitions(glint_scenes PRIVATE GLINT_ASSET_DIR="${GLINT_ASSET_DIR}"
  GLINT_SCENES_ASSIMP_NAME="$<TARGET_FILE_NAME:glint_scenes_assimp>"
  GLINT_SCENES_ASSIMP_BUILD="$<TARGET_FILE:glint_scenes_assimp>"
  GLINT_SCENES_ASSIMP_INSTALL="${CMAKE_INSTALL_FULL_LIBDIR}/$<TARGET_FILE_NAME:glint_scenes_assimp>")
target_link_libraries(glint_scenes
  PUBLIC glint::optics
  PRIVATE tomlplusplus::tomlplusplus glint_warnings)
