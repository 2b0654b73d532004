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
add_subdirectory(faults)

# The installed package: a C++ consumer with find_package(glint), the installed glint and
# Python package (tests/consumer/run.sh).
if(GLINT_BUILD_PYTHON)
  set(_consumer_env "")
  if(CMAKE_CXX_FLAGS MATCHES "sanitize=address")
    execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=libasan.so OUTPUT_VARIABLE _asan OUTPUT_STRIP_TRAILING_WHITESPACE)
    execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=libstdc++.so OUTPUT_VARIABLE _stdcxx OUTPUT_STRIP_TRAILING_WHITESPACE)
    set(_consumer_env "GLINT_PY_PRELOAD=${_asan}:${_stdcxx};ASAN_OPTIONS=detect_leaks=0:halt_on_error=1")
  endif()
  add_test(NAME Install.ConsumerFindsThePackage
           COMMAND ${PROJECT_SOURCE_DIR}/tests/consumer/run.sh ${CMAKE_BINARY_DIR} ${PROJECT_SOURCE_DIR} "${CMAKE_CXX_FLAGS}")
  set_tests_properties(Install.ConsumerFindsThePackage PROPERTIES TIMEOUT 900 ENVIRONMENT "${_consumer_env}")
endif()
