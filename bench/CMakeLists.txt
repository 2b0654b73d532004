add_executable(glint_bench bench_ideal.cpp)
target_link_libraries(glint_bench PRIVATE glint::raytrace glint::scenes glint::optics benchmark::benchmark glint_warnings)
