# glint::render — OSMesa snapshots and cairo plots. The OpenGL pass is a plugin
# (libglint_render_gl.so, the only target that links OSMesa), opened with dlopen when a
# snapshot is drawn: commands that draw nothing do not load OSMesa and its LLVM.
add_library(glint_render_gl MODULE src/gl_pass.cpp)
set_target_properties(glint_render_gl PROPERTIES PREFIX "lib" LIBRARY_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(glint_render_gl PRIVATE PkgConfig::OSMESA glint_warnings)

add_library(glint_render src/image.cpp src/colormap.cpp src/label.cpp src/snapshot.cpp src/plot.cpp src/style.cpp
  src/gl_loader.cpp)
add_library(glint::render ALIAS glint_render)
add_dependencies(glint_render glint_render_gl)
target_include_directories(glint_render PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
target_compile_definitions(glint_render PRIVATE
  GLINT_RENDER_GL_NAME="$<TARGET_FILE_NAME:glint_render_gl>"
  GLINT_RENDER_GL_BUILD="$<TARGET_FILE:glint_render_gl>"
  GLINT_RENDER_GL_INSTALL="${CMAKE_INSTALL_FULL_LIBDIR}/$<TARGET_FILE_NAME:glint_render_gl>")
target_link_libraries(glint_render
  PUBLIC glint::scenes glint::optics
  PRIVATE PkgConfig::CAIRO PNG::PNG ${CMAKE_DL_LIBS} glint_warnings)
