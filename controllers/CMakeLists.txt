# Controller templates, model templates and the template registry. Needs the plant (mcv_models) and the Riccati
# solver (mcv_verify); skipped with a message while either module is absent.
pkg_check_modules(IPOPT REQUIRED IMPORTED_TARGET ipopt)
if(NOT TARGET mcv_models OR NOT TARGET mcv_verify OR NOT TARGET mcv_geometry)
  message(STATUS "controllers: mcv_models, mcv_verify or mcv_geometry missing, mcv_controllers not built")
  return()
endif()
add_library(mcv_controllers
  arm_controllers.cpp
  controller.cpp
  linear_controllers.cpp
  model_templates.cpp
  path_controllers.cpp
  pose_math.cpp
  safe_controller.cpp
  small_qp.cpp
  template.cpp
  trajectory_mpc.cpp)
mcverify_module(mcv_controllers)
target_link_libraries(mcv_controllers PUBLIC mcv_core mcv_models mcv_geometry mcv_verify Eigen3::Eigen
                      PRIVATE yaml-cpp PkgConfig::IPOPT)
# Ipopt 3.11 has no CMake config (PITFALLS.md); its pkg-config flags carry -DHAVE_CSTDDEF.
target_compile_options(mcv_controllers PRIVATE -std=c++17)
