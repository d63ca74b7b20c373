# The repair loop over a seeded population of faulty designs (issue 15): bench_repair.
if(NOT TARGET mcv_synth)
  return()
endif()
mcverify_executable(bench_repair bench_repair.cpp)
target_link_libraries(bench_repair PRIVATE mcv_synth mcv_exec)
set_target_properties(bench_repair PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
# The open-door runs' real-time factor and figures, with the position-controlled baseline: door_run.
mcverify_executable(door_run door_run.cpp)
target_link_libraries(door_run PRIVATE mcv_synth mcv_exec)
set_target_properties(door_run PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
