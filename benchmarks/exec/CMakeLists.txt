# Executor benchmarks (Google Benchmark): balance real-time factor and control-tick cost.
if(NOT TARGET mcv_exec)
  return()
endif()
mcverify_executable(bench_exec exec_bench.cpp)
target_link_libraries(bench_exec PRIVATE mcv_exec benchmark::benchmark)
set_target_properties(bench_exec PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
# Profiling / integrator-accuracy driver (not a Google Benchmark): see balance_profile.cpp.
mcverify_executable(balance_profile balance_profile.cpp)
target_link_libraries(balance_profile PRIVATE mcv_exec)
set_target_properties(balance_profile PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
