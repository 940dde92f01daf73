# Benchmarks (Google Benchmark). Built with the project, never run as tests: performance is reported, not asserted.
add_executable(simulate_bench simulate_bench.cpp)
target_link_libraries(simulate_bench PRIVATE facebooth::capture_simulated facebooth::io benchmark::benchmark)
target_compile_definitions(simulate_bench PRIVATE FACEBOOTH_DATA_DIR="${FACEBOOTH_DATA_DIR}")
facebooth_target_defaults(simulate_bench)
