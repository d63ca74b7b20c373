#pragma once
// Convex hulls of point clouds (a perception-style obstacle input) by CGAL's convex_hull_3, as the triangle mesh
// fcl::Convex needs: hull vertices and triangles counter-clockwise seen from outside (PITFALLS.md: fcl accepts a
// reversed face silently, so faces come from the hull, never from the input).

#include <array>
#include <string>
#include <vector>

#include <Eigen/Dense>

namespace mcv::geometry {

struct ConvexHull {
  std::vector<Eigen::Vector3d> vertices;
  std::vector<std::array<int, 3>> triangles;  // indices into vertices, outward (counter-clockwise from outside)
};

// Throws mcv::InputError naming `where` for fewer than 4 points, a non-finite coordinate, or a cloud without
// volume (all points on one plane, line or point).
ConvexHull convex_hull(const std::vector<Eigen::Vector3d>& points, const std::string& where);

}  // namespace mcv::geometry
