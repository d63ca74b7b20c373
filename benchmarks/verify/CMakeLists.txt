# Certification throughput (trajectories per second) of the ensemble engine against a fixed-step RK4 loop.
mcverify_executable(bench_verify_throughput throughput.cpp)
target_link_libraries(bench_verify_throughput PRIVATE mcv_verify)
set_target_properties(bench_verify_throughput PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
# Exact sampling of a tiny safe set through an interval cover against plain rejection (level_set_sampling.cpp).
mcverify_executable(bench_level_set_sampling level_set_sampling.cpp)
target_link_libraries(bench_level_set_sampling PRIVATE mcv_verify)
set_target_properties(bench_level_set_sampling PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
