// Examples from the CAREX and DAREX benchmark collections (P. Benner, A. J. Laub, V. Mehrmann, "A collection of
// benchmark examples for the numerical solution of algebraic Riccati equations I: continuous-time case" and
// "II: discrete-time case", TU Chemnitz-Zwickau SPC 95_22 / 95_23, 1995; SLICOT BB01AD / BB02AD), generated
// here from their published definitions, numbered as in those reports. Badly scaled, ill-conditioned and
// singular-R examples included; exact solutions are checked where the collection gives them.

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <string>
#include <vector>

#include "verify/riccati.h"

namespace mcv::verify {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;

struct Example {
  std::string name;
  RiccatiKind kind;
  MatrixXd A, B, Q, R, S;
  MatrixXd X;  // exact solution when the collection gives one (else empty)
  // Bounds for this example: relative residual, and relative error of X (when X is known). Well-conditioned
  // examples get 1e-13 / 1e-12; ill-conditioned ones a bound from their condition number (the collection's
  // "parout" figures): the error bound is roughly cond * eps.
  double residual_tol = 1e-13;
  double error_tol = 1e-12;
};

MatrixXd mat(Eigen::Index r, Eigen::Index c, std::initializer_list<double> v) {
  MatrixXd M(r, c);
  auto it = v.begin();
  for (Eigen::Index i = 0; i < r; ++i)
    for (Eigen::Index j = 0; j < c; ++j) M(i, j) = *it++;
  return M;
}

MatrixXd eye(Eigen::Index n) { return MatrixXd::Identity(n, n); }

std::vector<Example> carex() {
  std::vector<Example> ex;
  const auto care = RiccatiKind::kContinuous;
  // 1.1 (carex 1): Laub 1979, Ex. 1.
  ex.push_back({"CAREX 1", care, mat(2, 2, {0, 1, 0, 0}), mat(2, 1, {0, 1}), mat(2, 2, {1, 0, 0, 2}), eye(1), {},
                mat(2, 2, {2, 1, 1, 2})});
  // 1.2: Laub 1979, Ex. 2.
  ex.push_back({"CAREX 2", care, mat(2, 2, {4, 3, -4.5, -3.5}), mat(2, 1, {1, -1}), mat(2, 2, {9, 6, 6, 4}), eye(1),
                {}, (1 + std::sqrt(2.0)) * mat(2, 2, {9, 6, 6, 4})});
  // 1.3: Beale and Shafai 1989, n = 4, m = 2.
  ex.push_back({"CAREX 3", care,
                mat(4, 4, {0, 1, 0, 0, 0, -1.89, 0.39, -5.53, 0, -0.034, -2.98, 2.43, 0.034, -0.0011, -0.99, -0.21}),
                mat(4, 2, {0, 0, 0.36, -1.6, -0.95, -0.032, 0.03, 0}),
                mat(4, 4, {2.313, 2.727, 0.688, 0.023, 2.727, 4.271, 1.148, 0.323, 0.688, 1.148, 0.313, 0.102, 0.023,
                           0.323, 0.102, 0.083}),
                eye(2), {}, {}});
  // 1.4: Bhattacharyya et al. 1983, binary distillation column, n = 8, m = 2.
  {
    MatrixXd A = MatrixXd::Zero(8, 8);
    const double diag[] = {-0.991, -1.051, -1.118, -1.548, -1.640, -1.721, -1.823, -1.943};
    const double sup[] = {0.529, 0.596, 0.596, 0.718, 0.799, 0.901, 1.021};
    const double sub[] = {0.522, 0.522, 0.522, 0.922, 0.922, 0.922, 0.922};
    for (int i = 0; i < 8; ++i) A(i, i) = diag[i];
    for (int i = 0; i < 7; ++i) {
      A(i, i + 1) = sup[i];
      A(i + 1, i) = sub[i];
    }
    MatrixXd B = 0.001 * mat(8, 2, {3.84, -2.88, 4.00, -3.04, 37.60, -2.80, 3.08, -2.32, 2.36, -3.32, 2.88, -3.82,
                                    3.08, -4.12, 3.00, -3.96});
    const MatrixXd Q12 = mat(4, 4, {0.5, 0, 0, 0.1, 0.1, 0, 0, 0, 0, 0.5, 0, 0, 0, 0, 0, 0});
    MatrixXd Q(8, 8);
    Q << eye(4), Q12, Q12.transpose(), 0.1 * eye(4);
    ex.push_back({"CAREX 4", care, A, B, Q, eye(2), {}, {}});
  }
  // 1.5: Patnaik et al. 1980, tubular ammonia reactor, n = 9, m = 3.
  ex.push_back({"CAREX 5", care,
                mat(9, 9, {-4.019, 5.12,   0,      0,     -2.082, 0,      0,      0,     0.87,
                           -0.346, 0.986,  0,      0,     -2.34,  0,      0,      0,     0.97,
                           -7.909, 15.407, -4.069, 0,     -6.45,  0,      0,      0,     2.68,
                           -21.816, 35.606, -0.339, -3.87, -17.8, 0,      0,      0,     7.39,
                           -60.196, 98.188, -7.907, 0.34, -53.008, 0,     0,      0,     20.4,
                           0,      0,      0,      0,     94.0,   -147.2, 0,      53.2,  0,
                           0,      0,      0,      0,     0,      94.0,   -147.2, 0,     0,
                           0,      0,      0,      0,     0,      12.8,   0,      -31.6, 0,
                           0,      0,      0,      0,     12.8,   0,      0,      18.8,  -31.6}),
                mat(9, 3, {0.010, -0.011, -0.151, 0.003, -0.021, 0, 0.009, -0.059, 0, 0.024, -0.162, 0, 0.068,
                           -0.445, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0}),
                eye(9), eye(3), {}, {}});
  // 2.1 (carex 7): Arnold and Laub 1984, eps = 1e-6: X(1,1) ~ 2e12, badly scaled.
  {
    const double d = 1e-6, dd = d * d, s = std::sqrt(1 + dd), s2 = 2 + s;
    Example e{"CAREX 7 (eps 1e-6)", care, mat(2, 2, {1, 0, 0, -2}), mat(2, 1, {d, 0}), MatrixXd::Ones(2, 2), eye(1),
              {}, mat(2, 2, {(1 + s) / dd, 1 / s2, 1 / s2, (1 - dd / (s2 * s2)) / 4})};
    e.error_tol = 1e-10;  // cond(X) ~ 1e13 but the error is dominated by the large entry, accurate to ~1e-12
    ex.push_back(e);
  }
  // 2.2 (carex 8): R nearly singular, eps = 1e-8.
  {
    const double d = 1e-8;
    Example e{"CAREX 8 (eps 1e-8)", care, mat(2, 2, {-0.1, 0, 0, -0.02}), mat(2, 2, {0.1, 0, 0.001, 0.01}),
              mat(2, 2, {100, 1000, 1000, 10000}), mat(2, 2, {1 + d, 1, 1, 1}), {}, {}};
    e.residual_tol = 1e-11;  // cond(R) ~ 4e8: R^{-1} in the residual itself carries ~1e-8 relative rounding
    ex.push_back(e);
  }
  // 2.3 (carex 9): Kenney, Laub, Wette 1989, Ex. 2, eps = 1e6: ill conditioned as eps -> infinity.
  {
    const double d = 1e6, s = std::sqrt(1 + 2 * d);
    ex.push_back({"CAREX 9 (eps 1e6)", care, mat(2, 2, {0, d, 0, 0}), mat(2, 1, {0, 1}), eye(2), eye(1), {},
                  mat(2, 2, {s / d, 1, 1, s})});
  }
  // 2.4 (carex 10): eps = 1e-7: Hamiltonian eigenvalues near the imaginary axis scale (Q = eps^2 I).
  {
    const double d = 1e-7, d1 = d + 1;
    const double x1 = (2 * d1 + std::sqrt(2 * d1 * d1 + 2) + std::sqrt(2.0) * d) / 2, x2 = x1 / (x1 - d1);
    Example e{"CAREX 10 (eps 1e-7)", care, mat(2, 2, {d1, 1, 1, d1}), eye(2), d * d * eye(2), eye(2), {},
              mat(2, 2, {x1, x2, x2, x1})};
    e.error_tol = 1e-9;  // Hamiltonian eigenvalues +-1.4e-7: the subspace condition is ~1e7, error ~1e7 eps
    ex.push_back(e);
  }
  // 2.5 (carex 11): indefinite Q; the closed loop -eps +- i reaches the imaginary axis at eps = 0 (the collection's
  // default, where no stabilizing solution exists); eps = 1e-6 keeps it just inside.
  {
    const double d = 1e-6;
    Example e{"CAREX 11 (eps 1e-6)", care, mat(2, 2, {3 - d, 1, 4, 2 - d}), MatrixXd::Ones(2, 1),
              mat(2, 2, {4 * d - 11, 2 * d - 5, 2 * d - 5, 2 * d - 2}), eye(1), {}, mat(2, 2, {2, 1, 1, 1})};
    e.error_tol = 1e-9;  // closed-loop eigenvalues 1e-6 from the axis: condition ~1e6
    ex.push_back(e);
  }
  // 2.6 (carex 12): eps = 1e6: ||A|| ~ 1e6, G = I / eps, Q spread over 12 orders.
  {
    const double d = 1e6, dd = d * d;
    const MatrixXd C = eye(3) - (2.0 / 3.0) * MatrixXd::Ones(3, 3);
    const MatrixXd A = d * (C * VectorXd::LinSpaced(3, 1, 3).asDiagonal() * C);
    MatrixXd Q = C * Eigen::Vector3d(1 / d, 1, d).asDiagonal() * C;
    Q = 0.5 * (Q + Q.transpose()).eval();
    const Eigen::Vector3d x(dd + std::sqrt(1 + dd * dd), 2 * dd + std::sqrt(d + 4 * dd * dd),
                            3 * dd + d * std::sqrt(1 + 9 * dd));
    Example e{"CAREX 12 (eps 1e6)", care, A, eye(3), Q, d * eye(3), {}, C * x.asDiagonal() * C};
    e.residual_tol = 1e-12;  // the exact X has entries from 1 to 6e12: rounding of its pieces alone is ~1e-13
    e.error_tol = 1e-10;
    ex.push_back(e);
  }
  // 2.7 (carex 13): stiff, eps = 1e-6 (entries up to 1e6).
  {
    const double d = 1e-6;
    ex.push_back({"CAREX 13 (eps 1e-6)", care,
                  mat(4, 4, {0, 0.4, 0, 0, 0, 0, 0.345, 0, 0, -0.524 / d, -0.465 / d, 0.262 / d, 0, 0, 0, -1 / d}),
                  mat(4, 1, {0, 0, 0, 1 / d}), Eigen::Vector4d(1, 0, 1, 0).asDiagonal().toDenseMatrix(), eye(1), {},
                  {}});
  }
  // 2.8 (carex 14): Hamiltonian and closed-loop eigenvalues within eps^2 / 2 of the imaginary axis; eps = 1e-3
  // here (5e-7 away). The collection's eps = 1e-6 (5e-13 away) is below options.boundary_tol: see the test below.
  {
    const double d = 1e-3;
    Example e{"CAREX 14 (eps 1e-3)", care, mat(4, 4, {-d, 1, 0, 0, -1, -d, 0, 0, 0, 0, d, 1, 0, 0, -1, d}),
              MatrixXd::Ones(4, 1), MatrixXd::Ones(4, 4), eye(1), {}, {}};
    e.residual_tol = 1e-11;  // eigenvalues eps^2 / 2 from the axis: the subspace condition is ~1/eps^2
    ex.push_back(e);
  }
  // 3.1 (carex 15): string of l = 20 high-speed vehicles, n = 39.
  {
    const int l = 20, n = 2 * l - 1;
    MatrixXd A = MatrixXd::Zero(n, n), B = MatrixXd::Zero(n, l), C = MatrixXd::Zero(l - 1, n);
    for (int i = 1; i <= l - 1; ++i) {
      const int j = 2 * i, k = j - 1;  // 1-based as in the definition
      A(k - 1, k - 1) = -1;
      A(j - 1, k - 1) = 1;
      A(j - 1, j) = -1;
      B(k - 1, i - 1) = 1;
      C(i - 1, j - 1) = 1;
    }
    A(n - 1, n - 1) = -1;
    B(n - 1, l - 1) = 1;
    ex.push_back({"CAREX 15 (l 20)", care, A, B, 10 * C.transpose() * C, eye(l), {}, {}});
  }
  // 3.2 (carex 16): circulant heat-flow-like problem, n = 64, exact X circulant.
  {
    const int n = 64;
    MatrixXd A = MatrixXd::Zero(n, n);
    for (int i = 0; i < n; ++i) {
      A(i, i) = -2;
      A(i, (i + 1) % n) = 1;
      A(i, (i + n - 1) % n) = 1;
    }
    VectorXd su(n), c(n);
    for (int j = 0; j < n; ++j) {
      const double cj = std::cos(2 * M_PI * j / n);
      su(j) = -2 + 2 * cj + std::sqrt(5 - 8 * cj + 4 * cj * cj);
    }
    for (int k = 0; k < n; ++k) {
      double s = 0;
      for (int j = 0; j < n; ++j) s += su(j) * std::cos(2 * M_PI * j * k / n);
      c(k) = s / n;
    }
    MatrixXd X(n, n);
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j) X(i, j) = c(std::abs(i - j));
    ex.push_back({"CAREX 16 (n 64)", care, A, eye(n), eye(n), eye(n), {}, X});
  }
  // 4.1 (carex 17): n = 21 chain, Hamiltonian eigenvalues on a circle: X(1, n) = sqrt(Q0 R) = 1 is known.
  {
    const int n = 21;
    MatrixXd A = MatrixXd::Zero(n, n), B = MatrixXd::Zero(n, 1), Q = MatrixXd::Zero(n, n);
    for (int i = 0; i + 1 < n; ++i) A(i, i + 1) = 1;
    B(n - 1, 0) = 1;
    Q(0, 0) = 1;
    Example e{"CAREX 17 (n 21)", care, A, B, Q, eye(1), {}, {}};
    e.residual_tol = 1e-12;  // X has entries spread over many orders (binomial-like growth)
    ex.push_back(e);
  }
  // 4.3 (carex 19): l = 30 coupled springs, n = 60.
  {
    const int l = 30, n = 2 * l;
    const double mu = 4, kappa = 1, delta = 4;
    MatrixXd T = MatrixXd::Zero(l, l);
    for (int i = 0; i < l; ++i) T(i, i) = (i == 0 || i == l - 1) ? 1 : 2;
    for (int i = 0; i + 1 < l; ++i) T(i, i + 1) = T(i + 1, i) = -1;
    MatrixXd A = MatrixXd::Zero(n, n);
    A.topRightCorner(l, l) = eye(l);
    A.bottomLeftCorner(l, l) = -kappa / mu * T;
    A.bottomRightCorner(l, l) = -delta / mu * eye(l);
    MatrixXd B = MatrixXd::Zero(n, 2);
    B(l, 0) = 1 / mu;
    B(n - 1, 1) = -1 / mu;
    ex.push_back({"CAREX 19 (l 30)", care, A, B, eye(n), eye(2), {}, {}});
  }
  return ex;
}

std::vector<Example> darex() {
  std::vector<Example> ex;
  const auto dare = RiccatiKind::kDiscrete;
  ex.push_back({"DAREX 1", dare, mat(2, 2, {4, 3, -4.5, -3.5}), mat(2, 1, {1, -1}), mat(2, 2, {9, 6, 6, 4}), eye(1), {},
                (1 + std::sqrt(5.0)) / 2 * mat(2, 2, {9, 6, 6, 4})});
  ex.push_back({"DAREX 2", dare, mat(2, 2, {0.9512, 0, 0, 0.9048}), mat(2, 2, {4.877, 4.877, -1.1895, 3.569}),
                mat(2, 2, {0.005, 0, 0, 0.02}), mat(2, 2, {1.0 / 3.0, 0, 0, 3}), {}, {}});
  // Singular R = 0.
  ex.push_back({"DAREX 3 (R = 0)", dare, mat(2, 2, {2, -1, 1, 0}), mat(2, 1, {1, 0}), mat(2, 2, {0, 0, 0, 1}),
                MatrixXd::Zero(1, 1), {}, eye(2)});
  // Singular R with a cross term, indefinite Q.
  {
    const double d = -4.0 / 11.0;
    ex.push_back({"DAREX 4 (R singular, S)", dare, mat(2, 2, {0, 1, 0, -1}), mat(2, 2, {1, 0, 2, 1}),
                  mat(2, 2, {d, d, d, 7.0 / 11.0}), mat(2, 2, {9, 3, 3, 1}), mat(2, 2, {3, 1, -1, 7}), {}});
  }
  ex.push_back({"DAREX 5", dare, mat(2, 2, {0, 1, 0, 0}), mat(2, 1, {0, 1}), mat(2, 2, {1, 2, 2, 4}), eye(1), {},
                mat(2, 2, {1, 2, 2, 2 + std::sqrt(5.0)})});
  {
    MatrixXd A = 0.998 * eye(4);
    A(0, 1) = 0.067;
    A(1, 0) = -0.067;
    A(2, 3) = 0.153;
    A(3, 2) = -0.153;
    ex.push_back({"DAREX 6", dare, A, mat(4, 2, {0.0033, 0.02, 0.1, -0.0007, 0.04, 0.0073, -0.0028, 0.1}),
                  mat(4, 4, {1.87, 0, 0, -0.244, 0, 0.744, 0.205, 0, 0, 0.205, 0.589, 0, -0.244, 0, 0, 1.048}),
                  eye(2), {}, {}});
  }
  ex.push_back({"DAREX 7", dare,
                mat(4, 4, {0.98475, -0.079903, 0.0009054, -0.0010765, 0.041588, 0.99899, -0.035855, 0.012684,
                           -0.54662, 0.044916, -0.32991, 0.19318, 2.6624, -0.10045, -0.92455, -0.26325}),
                mat(4, 2, {0.0037112, 0.0007361, -0.087051, 9.3411e-6, -1.19844, -4.1378e-4, -3.1927, 9.2535e-4}),
                0.01 * eye(4), eye(2), {}, {}});
  {
    MatrixXd U = MatrixXd::Ones(4, 4).triangularView<Eigen::Upper>();
    const MatrixXd B = -U + 2 * eye(4);
    MatrixXd C = U;
    C(0, 2) += 1;
    C(1, 3) += 1;
    C(3, 3) += 3;  // triu(ones(4)) + diag(ones(2,1), 2) + diag(3, 3): the 3 sits at (4, 4) in 1-based terms
    const MatrixXd Q0 = mat(4, 4, {2, -1, 0, 0, -1, 2, -1, 0, 0, -1, 2, 0, 0, 0, 0, 0});
    const MatrixXd A = B * mat(4, 4, {0.4, 0, 0, 0, 1, 0.6, 0, 0, 0, 1, 0.8, 0, 0, 0, 0, -0.999982}) * C;
    Example e{"DAREX 8 (eigenvalue -0.999982)", dare, A, B, C.transpose() * Q0 * C, eye(4), {}, {}};
    e.residual_tol = 1e-12;  // closed loop keeps a mode within 2e-5 of the unit circle
    ex.push_back(e);
  }
  ex.push_back({"DAREX 9", dare,
                0.01 * mat(5, 5, {95.407, 1.9643, 0.3597, 0.0673, 0.019, 40.849, 41.317, 16.084, 4.4679, 1.1971,
                                  12.217, 26.326, 36.149, 15.93, 12.383, 4.1118, 12.858, 27.209, 21.442, 40.976,
                                  0.1305, 0.5808, 1.875, 3.6162, 94.28}),
                0.01 * mat(5, 2, {0.0434, -0.0122, 2.6606, -1.0453, 3.753, -5.51, 3.6076, -6.6, 0.4617, -0.9148}),
                eye(5), eye(2), {}, {}});
  {
    MatrixXd A = MatrixXd::Zero(6, 6);
    A(0, 1) = A(1, 2) = A(3, 4) = A(4, 5) = 1;
    MatrixXd B = MatrixXd::Zero(6, 2);
    B(2, 0) = B(5, 1) = 1;
    const MatrixXd C = mat(2, 6, {1, 1, 0, 0, 0, 0, 0, 0, 0, 1, -1, 0});
    const MatrixXd D = mat(2, 2, {1, 0, 1, 0});
    ex.push_back({"DAREX 10 (S)", dare, A, B, C.transpose() * C, eye(2) + D.transpose() * D, C.transpose() * D, {}});
  }
  // 2.6 (darex 12): eps = 1e6, X = diag(1, 1 + eps^2): ill conditioned.
  {
    const double d = 1e6;
    Example e{"DAREX 12 (eps 1e6)", dare, mat(2, 2, {0, d, 0, 0}), mat(2, 1, {0, 1}), eye(2), eye(1), {},
              mat(2, 2, {1, 0, 0, 1 + d * d})};
    ex.push_back(e);
  }
  // darex 13: eps = 1e6, R = Q = eps I.
  {
    const double d = 1e6;
    const MatrixXd U = eye(3) - (2.0 / 3.0) * MatrixXd::Ones(3, 3);
    const MatrixXd A = U * Eigen::Vector3d(0, 1, 3).asDiagonal() * U;
    const MatrixXd X =
        d * U * Eigen::Vector3d(1, (1 + std::sqrt(5.0)) / 2, (9 + std::sqrt(85.0)) / 2).asDiagonal() * U;
    ex.push_back({"DAREX 13 (eps 1e6)", dare, A, eye(3), d * eye(3), d * eye(3), {}, X});
  }
  // darex 14: tau = 1e8, D = K = 1, r = 0.25: B = 1e-8, X(1,1) ~ 2.5e15, extremely badly scaled.
  {
    const double tau = 1e8, D = 1, K = 1, r = 0.25;
    const double alpha = 1 - D / tau, beta = K * D / tau;
    MatrixXd A = MatrixXd::Zero(4, 4);
    A(1, 0) = A(2, 1) = A(3, 2) = 1;
    A(0, 0) = alpha;
    MatrixXd B = MatrixXd::Zero(4, 1);
    B(0, 0) = beta;
    MatrixXd Q = MatrixXd::Zero(4, 4);
    Q(3, 3) = 1;
    const double dd0 = (alpha + 1) * (alpha - 1), dd = (r * tau / K / D) * tau / K / D;
    MatrixXd X = eye(4);
    X(0, 0) = dd * dd0 / 2 + 0.5 + std::sqrt(0.25 * (dd * dd0 + 1) * (dd * dd0 + 1) + dd);
    Example e{"DAREX 14 (tau 1e8)", dare, A, B, Q, MatrixXd::Constant(1, 1, r), {}, X};
    e.error_tol = 1e-8;  // X(1,1) = 5e7 + ... is computed from alpha = 1 - 1e-8: ~1e-8 relative input rounding
    ex.push_back(e);
  }
  // darex 15: n = 100 shift, X = diag(1, ..., n).
  {
    const int n = 100;
    MatrixXd A = MatrixXd::Zero(n, n);
    for (int i = 0; i + 1 < n; ++i) A(i, i + 1) = 1;
    MatrixXd B = MatrixXd::Zero(n, 1);
    B(n - 1, 0) = 1;
    ex.push_back({"DAREX 15 (n 100)", dare, A, B, eye(n), eye(1), {}, VectorXd::LinSpaced(n, 1, n).asDiagonal()});
  }
  return ex;
}

void check(const Example& e) {
  SCOPED_TRACE(e.name);
  const RiccatiResult r = e.kind == RiccatiKind::kContinuous ? solve_care(e.A, e.B, e.Q, e.R, e.S)
                                                             : solve_dare(e.A, e.B, e.Q, e.R, e.S);
  ASSERT_EQ(r.status, RiccatiStatus::kSolved) << r.message;
  EXPECT_LE(r.residual_rel, e.residual_tol);
  if (e.X.size() != 0) {
    EXPECT_LE((r.X - e.X).norm(), e.error_tol * e.X.norm());
  }
  if (e.kind == RiccatiKind::kContinuous)
    EXPECT_LT(r.closed_loop_eigenvalues.real().maxCoeff(), 0.0);
  else
    EXPECT_LT(r.closed_loop_eigenvalues.cwiseAbs().maxCoeff(), 1.0);
  const double err = e.X.size() ? (r.X - e.X).norm() / e.X.norm() : NAN;
  std::printf("  %-32s residual_rel %.2e  error %.2e  newton %d  rcond %.1e\n", e.name.c_str(), r.residual_rel, err,
              r.newton_steps, r.rcond);
}

TEST(Carex, Examples) {
  for (const Example& e : carex()) check(e);
}

TEST(Darex, Examples) {
  for (const Example& e : darex()) check(e);
}

TEST(Carex, Example14AtDefaultEpsilonIsTooCloseToTheAxis) {
  const double d = 1e-6;
  const MatrixXd A = mat(4, 4, {-d, 1, 0, 0, -1, -d, 0, 0, 0, 0, d, 1, 0, 0, -1, d});
  const RiccatiResult r = solve_care(A, MatrixXd::Ones(4, 1), MatrixXd::Ones(4, 4), eye(1));
  EXPECT_EQ(r.status, RiccatiStatus::kNoStabilizingSolution);
  EXPECT_EQ(r.message.rfind("the Hamiltonian pencil has eigenvalues on or too close to the imaginary axis", 0), 0u)
      << r.message;
}

TEST(Carex, ChainExampleKnownCorner) {
  // CAREX 17: the only published information about X is X(1, n) = X(n, 1) = sqrt(Q0 R) = 1.
  for (const Example& e : carex()) {
    if (e.name != "CAREX 17 (n 21)") continue;
    const RiccatiResult r = solve_care(e.A, e.B, e.Q, e.R);
    ASSERT_EQ(r.status, RiccatiStatus::kSolved);
    EXPECT_NEAR(r.X(0, e.A.rows() - 1), 1.0, 1e-10);
  }
}

}  // namespace
}  // namespace mcv::verify
