# Benchmarks (Google Benchmark). Run: build/bench/glint_bench
add_executable(glint_bench bench_main.cpp bench_ideal.cpp bench_localizer.cpp)
target_link_libraries(glint_bench PRIVATE glint::raytrace glint::scenes glint::localizer glint::optics benchmark::benchmark glint_warnings)
