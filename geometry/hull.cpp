#include "geometry/hull.h"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/convex_hull_3.h>

#include <cmath>
#include <map>

#include "core/error.h"

namespace mcv::geometry {
namespace {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point = Kernel::Point_3;
using Mesh = CGAL::Surface_mesh<Point>;

// Whether the cloud spans a volume: four affinely independent points (exact predicates).
bool has_volume(const std::vector<Point>& p) {
  std::size_t i1 = 0, i2 = 0;
  for (std::size_t i = 1; i < p.size() && !i1; ++i)
    if (p[i] != p[0]) i1 = i;
  if (!i1) return false;
  for (std::size_t i = 1; i < p.size() && !i2; ++i)
    if (!CGAL::collinear(p[0], p[i1], p[i])) i2 = i;
  if (!i2) return false;
  for (std::size_t i = 1; i < p.size(); ++i)
    if (!CGAL::coplanar(p[0], p[i1], p[i2], p[i])) return true;
  return false;
}

}  // namespace

ConvexHull convex_hull(const std::vector<Eigen::Vector3d>& points, const std::string& where) {
  if (points.size() < 4)
    throw InputError(where + ": expected at least 4 points for a convex obstacle, found " +
                     std::to_string(points.size()));
  std::vector<Point> p;
  p.reserve(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (!points[i].allFinite())
      throw InputError(where + "[" + std::to_string(i) + "]: expected finite coordinates");
    p.emplace_back(points[i].x(), points[i].y(), points[i].z());
  }
  if (!has_volume(p))
    throw InputError(where + ": the points lie on one plane (or line): a convex obstacle needs a volume");
  Mesh mesh;
  CGAL::convex_hull_3(p.begin(), p.end(), mesh);
  ConvexHull hull;
  std::map<Mesh::Vertex_index, int> index;
  for (Mesh::Vertex_index v : mesh.vertices()) {
    index[v] = static_cast<int>(hull.vertices.size());
    const Point& q = mesh.point(v);
    hull.vertices.emplace_back(q.x(), q.y(), q.z());
  }
  for (Mesh::Face_index f : mesh.faces()) {
    std::array<int, 3> t{};
    int k = 0;
    for (Mesh::Vertex_index v : CGAL::vertices_around_face(mesh.halfedge(f), mesh)) {
      if (k == 3) throw NumericalError(where + ": the convex hull has a face that is not a triangle");
      t[static_cast<std::size_t>(k++)] = index.at(v);
    }
    hull.triangles.push_back(t);
  }
  return hull;
}

}  // namespace mcv::geometry
