#pragma once
// CGAL's exact QP/LP solver (Quadratic_program with Gmpzf arithmetic) on double data, for the reference and
// certification paths of issue 10 (not for the 1 kHz loop: ~1-3 ms on 7 variables, PITFALLS.md). Doubles are
// exact in Gmpzf, so the answer is the exact optimum of the problem as given.
//
//   min  0.5 x' G x + c' x   s.t.  A x <= b     (x free; G symmetric positive semidefinite, or zero: an LP)

#include <Eigen/Dense>

namespace mcv::geometry {

struct ExactQpResult {
  bool feasible = false;
  bool unbounded = false;
  Eigen::VectorXd x;  // the optimum rounded to double (when feasible and bounded)
};

ExactQpResult solve_exact_qp(const Eigen::MatrixXd& G, const Eigen::VectorXd& c, const Eigen::MatrixXd& A,
                             const Eigen::VectorXd& b);

}  // namespace mcv::geometry
