add_executable(bench_projection bench_projection.cpp)
target_link_libraries(bench_projection PRIVATE partgrasp::engine benchmark::benchmark partgrasp_flags)

add_executable(bench_bish bench_bish.cpp)
target_link_libraries(bench_bish PRIVATE partgrasp::pipeline benchmark::benchmark partgrasp_flags)
target_compile_definitions(bench_bish PRIVATE PARTGRASP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

add_executable(bench_synth bench_synth.cpp)
target_link_libraries(bench_synth PRIVATE partgrasp::pipeline benchmark::benchmark partgrasp_flags)

add_executable(bench_perception bench_perception.cpp)
target_link_libraries(bench_perception PRIVATE partgrasp::pipeline benchmark::benchmark partgrasp_flags)

add_executable(bench_motion bench_motion.cpp)
target_link_libraries(bench_motion PRIVATE partgrasp::pipeline benchmark::benchmark partgrasp_flags)

add_executable(bench_grasp bench_grasp.cpp)
target_link_libraries(bench_grasp PRIVATE partgrasp::pipeline benchmark::benchmark partgrasp_flags)

add_executable(bench_physics bench_physics.cpp)
target_link_libraries(bench_physics PRIVATE partgrasp::pipeline benchmark::benchmark partgrasp_flags)
