# `cmake --install build --prefix P`: the glint executable (P/bin), the libraries (P/lib),
# their headers (P/include/glint/...), the CMake package (P/lib/cmake/glint: find_package(glint)
# gives the glint::* targets), the Python package (P/<site-packages>/glint, python/CMakeLists.txt),
# the shipped scenes and the fetched hand assets (P/share/glint).
include(CMakePackageConfigHelpers)
set(_glint_libs glint_optics glint_scenes glint_raytrace glint_localizer glint_render glint_studies)
add_library(glint_glint INTERFACE)
add_library(glint::glint ALIAS glint_glint)
target_link_libraries(glint_glint INTERFACE ${_glint_libs})
set_target_properties(glint_glint PROPERTIES EXPORT_NAME glint)
foreach(lib ${_glint_libs})
  string(REPLACE "glint_" "" _short ${lib})
  set_target_properties(${lib} PROPERTIES EXPORT_NAME ${_short} INSTALL_RPATH "$ORIGIN")
  install(DIRECTORY ${PROJECT_SOURCE_DIR}/${_short}/include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
endforeach()
install(TARGETS ${_glint_libs} glint_glint EXPORT glintTargets
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
# The plugins opened with dlopen (OpenGL: render/, assimp: scenes/), beside the libraries.
install(TARGETS glint_render_gl glint_scenes_assimp LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
file(RELATIVE_PATH _glint_bin_to_lib "/p/${CMAKE_INSTALL_BINDIR}" "/p/${CMAKE_INSTALL_LIBDIR}")
set_target_properties(glint PROPERTIES INSTALL_RPATH "$ORIGIN/${_glint_bin_to_lib}")
install(TARGETS glint RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
set(GLINT_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/glint)
install(EXPORT glintTargets NAMESPACE glint:: DESTINATION ${GLINT_CMAKE_DIR})
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/glintConfig.cmake.in ${CMAKE_BINARY_DIR}/glintConfig.cmake
                              INSTALL_DESTINATION ${GLINT_CMAKE_DIR})
write_basic_package_version_file(${CMAKE_BINARY_DIR}/glintConfigVersion.cmake VERSION ${PROJECT_VERSION}
                                 COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_BINARY_DIR}/glintConfig.cmake ${CMAKE_BINARY_DIR}/glintConfigVersion.cmake DESTINATION ${GLINT_CMAKE_DIR})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/scenes/ DESTINATION ${CMAKE_INSTALL_DATADIR}/glint/scenes FILES_MATCHING PATTERN "*.toml"
        PATTERN "*.csv" PATTERN "*.obj" PATTERN "include" EXCLUDE PATTERN "src" EXCLUDE)
install(DIRECTORY ${GLINT_ASSET_DIR}/hands DESTINATION ${CMAKE_INSTALL_DATADIR}/glint/assets OPTIONAL)
