#pragma once
// Seeded random matrices shared by the verify tests.

#include <Eigen/Dense>
#include <random>

#include "core/rng.h"

namespace mcv::verify::test_util {

// r x c matrix of independent standard normal entries drawn from `rng`, column by column.
inline Eigen::MatrixXd randn(Rng& rng, Eigen::Index r, Eigen::Index c) {
  std::normal_distribution<double> g;
  Eigen::MatrixXd M(r, c);
  for (Eigen::Index j = 0; j < c; ++j)
    for (Eigen::Index i = 0; i < r; ++i) M(i, j) = g(rng);
  return M;
}

}  // namespace mcv::verify::test_util
