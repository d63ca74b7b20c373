#include "verify/closed_loop.h"

#include <cmath>
#include <stdexcept>
#include <utility>

#include "core/error.h"

namespace mcv::verify {

const char* to_string(TimeModel m) {
  switch (m) {
    case TimeModel::kContinuous: return "continuous";
    case TimeModel::kSampledData: return "sampled_data";
    case TimeModel::kDiscrete: return "discrete";
  }
  return "unknown";
}

void ClosedLoop::control(double, const double*, double*) {
  throw std::logic_error(name() + ": control() is defined only for sampled-data loops");
}

void ClosedLoop::step(double, const double*, double*) {
  throw std::logic_error(name() + ": step() is defined only for discrete loops");
}

void ClosedLoop::jacobian(double, const double*, const double*, double*) {
  throw std::logic_error(name() + ": no analytic Jacobian (has_jacobian() is false)");
}

std::string ClosedLoop::explain_nonfinite(double, const double*, const double*) { return ""; }

namespace {

class FunctionContinuousLoop final : public ClosedLoop {
 public:
  FunctionContinuousLoop(int n, VectorField F, JacobianField J, std::string name)
      : n_(n), F_(std::move(F)), J_(std::move(J)), name_(std::move(name)) {}
  TimeModel time_model() const override { return TimeModel::kContinuous; }
  int state_dimension() const override { return n_; }
  void rhs(double t, const double* x, const double*, double* xdot) override { F_(t, x, xdot); }
  bool has_jacobian() const override { return static_cast<bool>(J_); }
  void jacobian(double t, const double* x, const double*, double* J) override {
    if (!J_) ClosedLoop::jacobian(t, x, nullptr, J);
    J_(t, x, J);
  }
  std::unique_ptr<ClosedLoop> clone() const override { return std::make_unique<FunctionContinuousLoop>(*this); }
  std::string name() const override { return name_; }

 private:
  int n_;
  VectorField F_;
  JacobianField J_;
  std::string name_;
};

class FunctionSampledDataLoop final : public ClosedLoop {
 public:
  FunctionSampledDataLoop(int n, int m, double T, PlantField f, ControlLaw k, std::string name)
      : n_(n), m_(m), T_(T), f_(std::move(f)), k_(std::move(k)), name_(std::move(name)) {}
  TimeModel time_model() const override { return TimeModel::kSampledData; }
  int state_dimension() const override { return n_; }
  int input_dimension() const override { return m_; }
  double period() const override { return T_; }
  void rhs(double t, const double* x, const double* u, double* xdot) override { f_(t, x, u, xdot); }
  void control(double t, const double* x, double* u) override { k_(t, x, u); }
  std::unique_ptr<ClosedLoop> clone() const override { return std::make_unique<FunctionSampledDataLoop>(*this); }
  std::string name() const override { return name_; }

 private:
  int n_, m_;
  double T_;
  PlantField f_;
  ControlLaw k_;
  std::string name_;
};

class FunctionDiscreteLoop final : public ClosedLoop {
 public:
  FunctionDiscreteLoop(int n, double T, NextStateMap Phi, std::string name)
      : n_(n), T_(T), Phi_(std::move(Phi)), name_(std::move(name)) {}
  TimeModel time_model() const override { return TimeModel::kDiscrete; }
  int state_dimension() const override { return n_; }
  double period() const override { return T_; }
  void rhs(double, const double*, const double*, double*) override {
    throw std::logic_error(name_ + ": rhs() is not defined for a discrete loop");
  }
  void step(double t, const double* x, double* x_next) override { Phi_(t, x, x_next); }
  std::unique_ptr<ClosedLoop> clone() const override { return std::make_unique<FunctionDiscreteLoop>(*this); }
  std::string name() const override { return name_; }

 private:
  int n_;
  double T_;
  NextStateMap Phi_;
  std::string name_;
};

void require_period(double T, const std::string& where) {
  require(std::isfinite(T) && T > 0.0, where + ": period T must be finite and > 0 (got " + std::to_string(T) + ")");
}

void require_finite(const Eigen::MatrixXd& M, const std::string& what) {
  require(M.allFinite(), what + ": entries must be finite");
}

}  // namespace

std::unique_ptr<ClosedLoop> make_continuous_loop(int n, VectorField F, JacobianField jacobian, std::string name) {
  require(n >= 1, "make_continuous_loop: n must be >= 1");
  require(static_cast<bool>(F), "make_continuous_loop: F is empty");
  return std::make_unique<FunctionContinuousLoop>(n, std::move(F), std::move(jacobian), std::move(name));
}

std::unique_ptr<ClosedLoop> make_sampled_data_loop(int n, int m, double T, PlantField f, ControlLaw k,
                                                   std::string name) {
  require(n >= 1, "make_sampled_data_loop: n must be >= 1");
  require(m >= 1, "make_sampled_data_loop: m must be >= 1");
  require_period(T, "make_sampled_data_loop");
  require(static_cast<bool>(f) && static_cast<bool>(k), "make_sampled_data_loop: f and k must be non-empty");
  return std::make_unique<FunctionSampledDataLoop>(n, m, T, std::move(f), std::move(k), std::move(name));
}

std::unique_ptr<ClosedLoop> make_discrete_loop(int n, double T, NextStateMap Phi, std::string name) {
  require(n >= 1, "make_discrete_loop: n must be >= 1");
  require_period(T, "make_discrete_loop");
  require(static_cast<bool>(Phi), "make_discrete_loop: Phi is empty");
  return std::make_unique<FunctionDiscreteLoop>(n, T, std::move(Phi), std::move(name));
}

std::unique_ptr<ClosedLoop> make_linear_continuous_loop(const Eigen::MatrixXd& A) {
  require(A.rows() >= 1 && A.rows() == A.cols(), "make_linear_continuous_loop: A must be square and non-empty");
  require_finite(A, "make_linear_continuous_loop: A");
  const int n = static_cast<int>(A.rows());
  return make_continuous_loop(
      n,
      [A, n](double, const double* x, double* xdot) {
        Eigen::Map<Eigen::VectorXd>(xdot, n).noalias() = A * Eigen::Map<const Eigen::VectorXd>(x, n);
      },
      [A, n](double, const double*, double* J) { Eigen::Map<Eigen::MatrixXd>(J, n, n) = A; }, "linear loop");
}

std::unique_ptr<ClosedLoop> make_linear_sampled_data_loop(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                                                          const Eigen::MatrixXd& K, double T) {
  require(A.rows() >= 1 && A.rows() == A.cols(), "make_linear_sampled_data_loop: A must be square and non-empty");
  require(B.rows() == A.rows() && B.cols() >= 1, "make_linear_sampled_data_loop: B must be n x m with m >= 1");
  require(K.rows() == B.cols() && K.cols() == A.rows(), "make_linear_sampled_data_loop: K must be m x n");
  require_finite(A, "make_linear_sampled_data_loop: A");
  require_finite(B, "make_linear_sampled_data_loop: B");
  require_finite(K, "make_linear_sampled_data_loop: K");
  const int n = static_cast<int>(A.rows()), m = static_cast<int>(B.cols());
  return make_sampled_data_loop(
      n, m, T,
      [A, B, n, m](double, const double* x, const double* u, double* xdot) {
        Eigen::Map<Eigen::VectorXd>(xdot, n).noalias() =
            A * Eigen::Map<const Eigen::VectorXd>(x, n) + B * Eigen::Map<const Eigen::VectorXd>(u, m);
      },
      [K, n, m](double, const double* x, double* u) {
        Eigen::Map<Eigen::VectorXd>(u, m).noalias() = -K * Eigen::Map<const Eigen::VectorXd>(x, n);
      },
      "linear sampled-data loop");
}

std::unique_ptr<ClosedLoop> make_linear_discrete_loop(const Eigen::MatrixXd& A, double T) {
  require(A.rows() >= 1 && A.rows() == A.cols(), "make_linear_discrete_loop: A must be square and non-empty");
  require_finite(A, "make_linear_discrete_loop: A");
  const int n = static_cast<int>(A.rows());
  return make_discrete_loop(
      n, T,
      [A, n](double, const double* x, double* xn) {
        Eigen::Map<Eigen::VectorXd>(xn, n).noalias() = A * Eigen::Map<const Eigen::VectorXd>(x, n);
      },
      "linear discrete loop");
}

}  // namespace mcv::verify
