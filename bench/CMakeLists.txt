add_executable(bench_projection bench_projection.cpp)
target_link_libraries(bench_projection PRIVATE partgrasp::engine benchmark::benchmark partgrasp_flags)
