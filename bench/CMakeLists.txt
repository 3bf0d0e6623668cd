add_executable(optivol_bench render_bench.cpp)
target_link_libraries(optivol_bench PRIVATE optivol_core benchmark::benchmark)
target_compile_definitions(optivol_bench PRIVATE OPTIVOL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# Writes the bench's blob volume as raw + JSON sidecar for the VTK comparison.
add_executable(optivol_bench_scene write_bench_scene.cpp)
target_link_libraries(optivol_bench_scene PRIVATE optivol_core)
