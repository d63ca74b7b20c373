# The executor: control systems composed from templates, the fixed-rate zero-order-hold run loop, trajectories,
# success criteria and task specifications.
if(NOT TARGET mcv_controllers)
  message(STATUS "exec: mcv_controllers missing, mcv_exec not built")
  return()
endif()
add_library(mcv_exec
  control_system.cpp
  executor.cpp
  obligation.cpp
  obligations/actuator_limits.cpp
  obligations/collision_free.cpp
  obligations/impedance_passivity.cpp
  obligations/interface.cpp
  obligations/model_fidelity.cpp
  obligations/model_stability.cpp
  obligations/plant_stability.cpp
  obligations/registry.cpp
  obligations/riccati.cpp
  obligations/safe_set_boundary.cpp
  obligations/safety_feasibility.cpp
  obligations/safety_invariance.cpp
  obligations/task_convergence.cpp
  obligations/task_success.cpp
  plant_closed_loop.cpp
  reference_designs.cpp
  sampled_obligation.cpp
  success.cpp
  task_run.cpp
  task_spec.cpp)
mcverify_module(mcv_exec)
target_link_libraries(mcv_exec PUBLIC mcv_controllers mcv_geometry mcv_models mcv_core PRIVATE yaml-cpp)
