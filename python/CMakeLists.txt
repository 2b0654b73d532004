# `import glint`: the pybind11 module glint._core and the package python/glint, assembled in
# the build tree under python/ (PYTHONPATH=build/python) and installed into the prefix's
# site-packages. Built for Debian's python3 (its numpy, pytest and pybind11 packages).
find_package(pybind11 2.6 CONFIG REQUIRED)
pybind11_add_module(glint_python MODULE NO_EXTRAS src/module.cpp)
set_target_properties(glint_python PROPERTIES
  OUTPUT_NAME _core
  LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/python/glint)
target_link_libraries(glint_python PRIVATE glint::studies glint_warnings)
# The package's Python files beside the module, copied again whenever they change.
add_custom_command(
  OUTPUT ${CMAKE_BINARY_DIR}/python/glint/__init__.py
  COMMAND ${CMAKE_COMMAND} -E copy_if_different ${CMAKE_CURRENT_SOURCE_DIR}/glint/__init__.py
          ${CMAKE_BINARY_DIR}/python/glint/__init__.py
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/glint/__init__.py)
add_custom_target(glint_python_files ALL DEPENDS ${CMAKE_BINARY_DIR}/python/glint/__init__.py)
add_dependencies(glint_python glint_python_files)

# site-packages below the install prefix, e.g. lib/python3.11/site-packages.
execute_process(
  COMMAND ${Python3_EXECUTABLE} -c "import sysconfig; print(sysconfig.get_path('platlib', 'posix_prefix', vars={'platbase': '.', 'base': '.'}))"
  OUTPUT_VARIABLE GLINT_PY_SITE OUTPUT_STRIP_TRAILING_WHITESPACE)
string(REGEX REPLACE "^\\./" "" GLINT_PY_SITE "${GLINT_PY_SITE}")
set(GLINT_PYTHON_INSTALL_DIR "${GLINT_PY_SITE}" CACHE STRING "Where `cmake --install` puts the glint package, relative to the prefix")
file(RELATIVE_PATH _rel "/p/${GLINT_PYTHON_INSTALL_DIR}/glint" "/p/${CMAKE_INSTALL_LIBDIR}")
set_target_properties(glint_python PROPERTIES INSTALL_RPATH "$ORIGIN/${_rel}")
install(TARGETS glint_python LIBRARY DESTINATION ${GLINT_PYTHON_INSTALL_DIR}/glint COMPONENT python)
install(FILES glint/__init__.py DESTINATION ${GLINT_PYTHON_INSTALL_DIR}/glint COMPONENT python)

# The Python tests (pytest), run by ctest. A sanitized build's module needs the ASan runtime
# loaded first into the (uninstrumented) interpreter.
if(GLINT_BUILD_TESTS)
  set(_env "PYTHONPATH=${CMAKE_BINARY_DIR}/python" "GLINT_EXE=$<TARGET_FILE:glint>" "GLINT_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
  if(CMAKE_CXX_FLAGS MATCHES "sanitize=address")
    # libstdc++ too: ASan intercepts __cxa_throw only when libstdc++ is loaded before it runs.
    execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=libasan.so OUTPUT_VARIABLE _asan OUTPUT_STRIP_TRAILING_WHITESPACE)
    execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=libstdc++.so OUTPUT_VARIABLE _stdcxx OUTPUT_STRIP_TRAILING_WHITESPACE)
    list(APPEND _env "LD_PRELOAD=${_asan}:${_stdcxx}" "ASAN_OPTIONS=detect_leaks=0:halt_on_error=1")
  endif()
  add_test(NAME Python.pytest
           COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/tests)
  set_tests_properties(Python.pytest PROPERTIES ENVIRONMENT "${_env}" TIMEOUT 1200)
endif()
