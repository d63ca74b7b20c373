#include "controllers/small_qp.h"

#include <cmath>
#include <limits>

#include "core/error.h"

namespace mcv::controllers {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
// |z' n| below this (relative to |n|^2 |Ginv|) counts as a zero primal direction: n depends on the active normals.
constexpr double kDependent = 1e-12;

struct Directions {
  Eigen::VectorXd z, r;
};

Directions directions(const Eigen::MatrixXd& Ginv, const Eigen::MatrixXd& A, const std::vector<int>& active,
                      const Eigen::VectorXd& n) {
  Directions d;
  const Eigen::VectorXd Gn = Ginv * n;
  if (active.empty()) {
    d.z = Gn;
    d.r.resize(0);
    return d;
  }
  Eigen::MatrixXd N(n.size(), static_cast<Eigen::Index>(active.size()));
  for (std::size_t j = 0; j < active.size(); ++j) N.col(static_cast<Eigen::Index>(j)) = -A.row(active[j]).transpose();
  const Eigen::MatrixXd GN = Ginv * N;
  d.r = (N.transpose() * GN).ldlt().solve(GN.transpose() * n);
  d.z = Gn - GN * d.r;
  return d;
}

}  // namespace

SmallQpResult solve_small_qp(const Eigen::MatrixXd& Ginv, const Eigen::VectorXd& x0, const Eigen::MatrixXd& A,
                             const Eigen::VectorXd& b, double tolerance) {
  const Eigen::Index n = x0.size(), m = b.size();
  require(Ginv.rows() == n && Ginv.cols() == n && A.rows() == m && A.cols() == n,
          "solve_small_qp: inconsistent sizes");
  SmallQpResult res;
  res.x = x0;
  std::vector<double> u;  // multipliers of res.active
  const int max_iterations = static_cast<int>(10 * (n + m) + 10);
  const double scale = Ginv.norm();
  while (true) {
    const Eigen::VectorXd s = b - A * res.x;  // slacks: >= 0 when satisfied
    Eigen::Index p = 0;
    if (m == 0 || s.minCoeff(&p) >= -tolerance) break;
    double up = 0.0;
    const Eigen::VectorXd np = -A.row(p).transpose();
    bool added = false;
    while (!added) {
      if (++res.iterations > max_iterations) {
        res.status = SmallQpResult::Status::kIterationLimit;
        return res;
      }
      const Directions d = directions(Ginv, A, res.active, np);
      double t1 = kInf;
      std::size_t l = 0;
      for (std::size_t j = 0; j < res.active.size(); ++j)
        if (d.r[static_cast<Eigen::Index>(j)] > 0.0 && u[j] / d.r[static_cast<Eigen::Index>(j)] < t1) {
          t1 = u[j] / d.r[static_cast<Eigen::Index>(j)];
          l = j;
        }
      const double zn = d.z.dot(np);
      const double sp = b[p] - A.row(p).dot(res.x);
      const double t2 = zn > kDependent * scale * np.squaredNorm() ? -sp / zn : kInf;
      const double t = std::min(t1, t2);
      if (!std::isfinite(t)) {
        res.status = SmallQpResult::Status::kInfeasible;
        return res;
      }
      if (std::isfinite(t2)) res.x += t * d.z;
      for (std::size_t j = 0; j < res.active.size(); ++j) u[j] -= t * d.r[static_cast<Eigen::Index>(j)];
      up += t;
      if (std::isfinite(t2) && t2 <= t1) {
        res.active.push_back(static_cast<int>(p));
        u.push_back(up);
        added = true;
      } else {
        res.active.erase(res.active.begin() + static_cast<std::ptrdiff_t>(l));
        u.erase(u.begin() + static_cast<std::ptrdiff_t>(l));
      }
    }
  }
  res.multipliers = Eigen::Map<const Eigen::VectorXd>(u.data(), static_cast<Eigen::Index>(u.size()));
  return res;
}

}  // namespace mcv::controllers
