# Fault injection (docs/robustness.md): a full disk and failing fsyncs through an LD_PRELOAD
# shim, two runs into one folder, kills, corrupted journals, swapped meshes, symbolic links.
add_library(glint_fail_writes MODULE fail_writes.cpp)
# The shim stands between glint and libc: never instrumented itself.
target_compile_options(glint_fail_writes PRIVATE -fno-sanitize=all)
target_link_options(glint_fail_writes PRIVATE -fno-sanitize=all)
target_link_libraries(glint_fail_writes PRIVATE ${CMAKE_DL_LIBS})
glint_add_test(test_faults SOURCES test_faults.cpp LIBS OpenSSL::Crypto)
target_compile_definitions(test_faults PRIVATE GLINT_EXE="$<TARGET_FILE:glint>" GLINT_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                           GLINT_FAULT_SHIM="$<TARGET_FILE:glint_fail_writes>" GLINT_ASSET_DIR="${GLINT_ASSET_DIR}")
add_dependencies(test_faults glint glint_fail_writes)
