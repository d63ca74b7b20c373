#pragma once
// A small dense strictly convex QP solver for the SafeController's 1 kHz projection (issue 10): no Debian package
// offers a QP solver fast enough (CGAL's exact solver takes ~1-3 ms on 7 variables, PITFALLS.md; Ipopt is slower
// and not thread safe), so this one is ours, tested against CGAL's exact solutions on random instances
// (tests/controllers/small_qp_test.cc).
//
//   min  0.5 (x - x0)' G (x - x0)   s.t.  A x <= b
//
// by the dual active-set method of Goldfarb and Idnani (1983): start at the unconstrained minimiser x0, add the
// most violated constraint, take the step along its G-projected direction that restores it while keeping the
// multipliers of the active set non-negative (dropping a constraint whose multiplier reaches zero), until every
// constraint holds within `tolerance`. The primal and dual directions are formed directly from the active
// normals N: z = (Ginv - Ginv N S^-1 N' Ginv) n, r = S^-1 N' Ginv n with S = N' Ginv N (no factor updates: n is
// small). The problem is infeasible when a violated constraint admits no step. G must be symmetric positive
// definite and is given through its inverse Ginv (the SafeController's metric is M^-1, whose inverse is M).

#include <Eigen/Dense>
#include <vector>

namespace mcv::controllers {

struct SmallQpResult {
  enum class Status { kSolved, kInfeasible, kIterationLimit };
  Status status = Status::kSolved;
  Eigen::VectorXd x;
  std::vector<int> active;          // indices of the active constraints at the solution
  Eigen::VectorXd multipliers;      // one per active constraint, >= 0
  int iterations = 0;
};

// Ginv n x n SPD, x0 n, A m x n, b m. tolerance: the allowed constraint violation (absolute).
SmallQpResult solve_small_qp(const Eigen::MatrixXd& Ginv, const Eigen::VectorXd& x0, const Eigen::MatrixXd& A,
                             const Eigen::VectorXd& b, double tolerance = 1e-10);

}  // namespace mcv::controllers
