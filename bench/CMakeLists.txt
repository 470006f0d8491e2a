# Benchmarks (Google Benchmark). Run them through bench/run_benchmarks.sh (./run bench), which
# writes results/bench/*.json and a markdown summary; timing never goes into a unit test.
add_executable(bench_quadrature bench_quadrature.cpp)
target_link_libraries(bench_quadrature PRIVATE nefem benchmark::benchmark)
target_compile_definitions(bench_quadrature PRIVATE NEFEM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_compile_options(bench_quadrature PRIVATE -Wall -Wextra)
set_target_properties(bench_quadrature PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
