# Controller templates, model templates and the template registry. Needs the plant (mcv_models) and the Riccati
# solver (mcv_verify); skipped with a message while either module is absent.
if(NOT TARGET mcv_models OR NOT TARGET mcv_verify)
  message(STATUS "controllers: mcv_models or mcv_verify missing, mcv_controllers not built")
  return()
endif()
add_library(mcv_controllers
  arm_controllers.cpp
  controller.cpp
  linear_controllers.cpp
  model_templates.cpp
  path_controllers.cpp
  pose_math.cpp
  template.cpp)
mcverify_module(mcv_controllers)
target_link_libraries(mcv_controllers PUBLIC mcv_core mcv_models mcv_verify Eigen3::Eigen PRIVATE yaml-cpp)
