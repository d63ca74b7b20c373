# Plant micro-benchmark (Google Benchmark): forward dynamics, mass matrix, Jacobian, one 1 ms advance().
mcverify_executable(bench_plant plant_bench.cpp)
target_link_libraries(bench_plant PRIVATE mcv_models benchmark::benchmark)
set_target_properties(bench_plant PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
