# libFuzzer harnesses, built by scripts/fuzz.sh with clang and
# -fsanitize=fuzzer-no-link,address,undefined on the libraries.
foreach(h fuzz_scene fuzz_obj fuzz_measurements fuzz_localizers fuzz_journal)
  add_executable(${h} ${h}.cpp)
  target_link_options(${h} PRIVATE -fsanitize=fuzzer)
endforeach()
target_link_libraries(fuzz_scene PRIVATE glint::scenes)
# The streaming OBJ reader against assimp, through the mesh plugin's table.
target_link_libraries(fuzz_obj PRIVATE glint::scenes)
target_include_directories(fuzz_obj PRIVATE ${PROJECT_SOURCE_DIR}/scenes/src)
target_link_libraries(fuzz_measurements PRIVATE glint::localizer)
target_link_libraries(fuzz_localizers PRIVATE glint::localizer)
# The journal reader, compiled in (the studies library links the whole renderer).
target_sources(fuzz_journal PRIVATE ${PROJECT_SOURCE_DIR}/studies/src/journal.cpp ${PROJECT_SOURCE_DIR}/studies/src/files.cpp)
target_include_directories(fuzz_journal PRIVATE ${PROJECT_SOURCE_DIR}/studies/include)
target_compile_definitions(fuzz_journal PRIVATE GLINT_VERSION="${PROJECT_VERSION}")
target_link_libraries(fuzz_journal PRIVATE glint::optics OpenSSL::Crypto)
