# Benchmarks (Google Benchmark). Run: build/bench/glint_bench
add_executable(glint_bench bench_main.cpp bench_floor.cpp bench_ideal.cpp bench_localizer.cpp bench_render.cpp bench_studies.cpp)
target_link_libraries(glint_bench PRIVATE glint::studies glint::raytrace glint::scenes glint::localizer glint::render glint::optics benchmark::benchmark glint_warnings)
target_compile_definitions(glint_bench PRIVATE GLINT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
