# Whole-body collision geometry (issue 10): the arms' conservative link capsules, box and point-cloud obstacles
# (CGAL convex hulls), signed distances with witness points and their joint-space gradients, and continuous
# collision checks between control ticks, on FCL; CGAL's exact QP solver. CGAL stays in hull.cpp and exact_qp.cpp
# (PITFALLS.md: heavy to compile).
find_package(fcl REQUIRED)
find_package(CGAL REQUIRED)
if(NOT TARGET mcv_models)
  message(STATUS "geometry: mcv_models missing, mcv_geometry not built")
  return()
endif()
add_library(mcv_geometry capsules.cpp collision_world.cpp exact_qp.cpp hull.cpp scene_collision.cpp)
mcverify_module(mcv_geometry)
target_link_libraries(mcv_geometry PUBLIC mcv_models mcv_core Eigen3::Eigen PRIVATE fcl CGAL::CGAL)
# FCL's and CGAL's interface flags may carry -std=c++11: the project's standard after them.
target_compile_options(mcv_geometry PRIVATE -std=c++17)
