#include "geometry/exact_qp.h"

#include <CGAL/Gmpzf.h>
#include <CGAL/QP_functions.h>
#include <CGAL/QP_models.h>

#include "core/error.h"

namespace mcv::geometry {

ExactQpResult solve_exact_qp(const Eigen::MatrixXd& G, const Eigen::VectorXd& c, const Eigen::MatrixXd& A,
                             const Eigen::VectorXd& b) {
  const Eigen::Index n = c.size(), m = b.size();
  require(G.rows() == n && G.cols() == n && A.rows() == m && A.cols() == n && G.allFinite() && c.allFinite() &&
              A.allFinite() && b.allFinite(),
          "solve_exact_qp: inconsistent sizes or non-finite data");
  using Program = CGAL::Quadratic_program<double>;
  Program qp(CGAL::SMALLER, false, 0, false, 0);  // A x <= b, every variable free (PITFALLS.md)
  for (Eigen::Index i = 0; i < n; ++i) {
    qp.set_c(static_cast<int>(i), c[i]);
    for (Eigen::Index j = 0; j <= i; ++j)
      if (G(i, j) != 0.0) qp.set_d(static_cast<int>(i), static_cast<int>(j), G(i, j));  // CGAL's D is G / 2: 2D = G
  }
  for (Eigen::Index r = 0; r < m; ++r) {
    for (Eigen::Index i = 0; i < n; ++i)
      if (A(r, i) != 0.0) qp.set_a(static_cast<int>(i), static_cast<int>(r), A(r, i));
    qp.set_b(static_cast<int>(r), b[r]);
  }
  const CGAL::Quadratic_program_solution<CGAL::Gmpzf> sol = CGAL::solve_quadratic_program(qp, CGAL::Gmpzf());
  ExactQpResult out;
  out.feasible = !sol.is_infeasible();
  out.unbounded = sol.is_unbounded();
  if (!out.feasible || out.unbounded) return out;
  out.x.resize(n);
  Eigen::Index i = 0;
  for (auto it = sol.variable_values_begin(); it != sol.variable_values_end(); ++it, ++i) out.x[i] = CGAL::to_double(*it);
  return out;
}

}  // namespace mcv::geometry
