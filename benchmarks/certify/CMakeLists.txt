# Balance certification: plant_stability of the real sampled-data Gen3 balance loop (linearize + certify) and the
# throughput of sampled nonlinear trajectories of that loop (verify's ensemble engine on exec's plant loops).
if(NOT TARGET mcv_exec)
  return()
endif()
mcverify_executable(bench_certify_balance balance_certify.cpp)
target_link_libraries(bench_certify_balance PRIVATE mcv_exec mcv_verify)
set_target_properties(bench_certify_balance PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
