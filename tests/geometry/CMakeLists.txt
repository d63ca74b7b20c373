# Whole-body collision geometry on FCL and CGAL (issue 10), on the real Simbody arms.
if(NOT TARGET mcv_geometry)
  return()
endif()
mcverify_test(geometry geometry_collision_test collision_test.cc)
target_link_libraries(geometry_collision_test PRIVATE mcv_geometry)
