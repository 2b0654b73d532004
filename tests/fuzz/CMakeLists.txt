# libFuzzer harnesses (issue 8), built by scripts/fuzz.sh with clang and
# -fsanitize=fuzzer-no-link,address,undefined on the libraries.
foreach(h fuzz_scene fuzz_measurements fuzz_localizers)
  add_executable(${h} ${h}.cpp)
  target_link_options(${h} PRIVATE -fsanitize=fuzzer)
endforeach()
target_link_libraries(fuzz_scene PRIVATE glint::scenes)
target_link_libraries(fuzz_measurements PRIVATE glint::localizer)
target_link_libraries(fuzz_localizers PRIVATE glint::localizer)
