include(GoogleTest)

# One test executable per module folder; each links only the module it tests.
function(glint_add_test name)
  cmake_parse_arguments(T "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests/common)
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest GTest::gtest_main glint_warnings)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endfunction()

add_subdirectory(optics)
add_subdirectory(scenes)
add_subdirectory(localizer)
add_subdirectory(raytrace)
add_subdirectory(render)
add_subdirectory(studies)
add_subdirectory(app)
