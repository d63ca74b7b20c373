#pragma once
// The closed loop the certification engine analyses: what really runs, as one object.
//
// Three time models:
//   kContinuous   x' = F(t, x)                    controllers evaluated inside F (continuous feedback);
//   kSampledData  x' = f(t, x, u),  u(t) = k(t_j, x(t_j)) for t in [t_j, t_j + T), t_j = t0 + j T
//                 (zero-order hold: a continuous plant and a controller sampled every period T);
//   kDiscrete     x_{j+1} = Phi(t_j, x_j),  t_j = t0 + j T (next-state map; T is the time of one step).
// The one-period map of a sampled-data loop is Phi(x) = flow of x' = f(t, x, k(x)) over [t_j, t_j + T].
//
// Thread-safety contract: one instance is used by one thread at a time. Engines that run several workers call
// clone() once per worker (on the calling thread, before the workers start) and give each worker its own copy;
// the evaluation methods are therefore non-const and may use mutable scratch space or a non-thread-safe plant
// (a Simbody State). clone() itself must be callable on a const object; a loop built from re-entrant functions
// may return a cheap copy.

#include <Eigen/Dense>
#include <functional>
#include <memory>
#include <string>

namespace mcv::verify {

enum class TimeModel { kContinuous, kSampledData, kDiscrete };
const char* to_string(TimeModel m);  // "continuous", "sampled_data", "discrete"

class ClosedLoop {
 public:
  virtual ~ClosedLoop() = default;

  virtual TimeModel time_model() const = 0;
  // n: state dimension (>= 1).
  virtual int state_dimension() const = 0;
  // m: dimension of the held input u (kSampledData only; 0 otherwise).
  virtual int input_dimension() const { return 0; }
  // T > 0: control period (kSampledData) or step time (kDiscrete); 0 for kContinuous.
  virtual double period() const { return 0.0; }

  // kContinuous: xdot = F(t, x) (u is nullptr). kSampledData: xdot = f(t, x, u) with u (length m) held.
  // x and xdot have length n. Must not be called for kDiscrete. Non-finite output signals a failed evaluation.
  virtual void rhs(double t, const double* x, const double* u, double* xdot) = 0;
  // kSampledData: u = k(t, x) (length m), evaluated at every control tick. Default: throws std::logic_error.
  virtual void control(double t, const double* x, double* u);
  // kDiscrete: x_next = Phi(t, x). Default: throws std::logic_error.
  virtual void step(double t, const double* x, double* x_next);

  // Optional analytic Jacobian of rhs with respect to x (n x n, column-major into J), u held as in rhs.
  virtual bool has_jacobian() const { return false; }
  virtual void jacobian(double t, const double* x, const double* u, double* J);

  // Why an evaluation at (t, x) is not finite, in words that name the expression and the state, for messages
  // (called only after a non-finite rhs, control or step value): with u == nullptr the loop's own inputs (the
  // controller at x), else the held u. "" when the loop cannot say more than the numbers (the default).
  virtual std::string explain_nonfinite(double t, const double* x, const double* u);

  // A new instance with the same behaviour, for another worker thread (see the contract above).
  virtual std::unique_ptr<ClosedLoop> clone() const = 0;

  // Human-readable name for reports.
  virtual std::string name() const { return "closed loop"; }
};

// Closed loops from plain functions. The functions are shared by clones and must therefore be re-entrant
// (pure functions of their arguments); wrap a non-re-entrant model in your own ClosedLoop subclass instead.
using VectorField = std::function<void(double t, const double* x, double* xdot)>;
using PlantField = std::function<void(double t, const double* x, const double* u, double* xdot)>;
using ControlLaw = std::function<void(double t, const double* x, double* u)>;
using NextStateMap = std::function<void(double t, const double* x, double* x_next)>;
using JacobianField = std::function<void(double t, const double* x, double* J)>;  // n x n column-major

// x' = F(t, x). Throws InputError when n < 1 or F is empty. `jacobian` may be empty.
std::unique_ptr<ClosedLoop> make_continuous_loop(int n, VectorField F, JacobianField jacobian = {},
                                                 std::string name = "continuous loop");
// x' = f(t, x, u), u = k(t_j, x(t_j)) held over [t_j, t_j + T). Throws InputError when n < 1, m < 1, T <= 0 or
// not finite, or a function is empty.
std::unique_ptr<ClosedLoop> make_sampled_data_loop(int n, int m, double T, PlantField f, ControlLaw k,
                                                   std::string name = "sampled-data loop");
// x_{j+1} = Phi(t_j, x_j) with step time T > 0.
std::unique_ptr<ClosedLoop> make_discrete_loop(int n, double T, NextStateMap Phi,
                                               std::string name = "discrete loop");

// The linear loops x' = A x (continuous), x' = A x + B u with u = -K x sampled every T, x_{j+1} = A x_j.
// Throws InputError naming the argument on inconsistent sizes or non-finite entries.
std::unique_ptr<ClosedLoop> make_linear_continuous_loop(const Eigen::MatrixXd& A);
std::unique_ptr<ClosedLoop> make_linear_sampled_data_loop(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                                                          const Eigen::MatrixXd& K, double T);
std::unique_ptr<ClosedLoop> make_linear_discrete_loop(const Eigen::MatrixXd& A, double T = 1.0);

}  // namespace mcv::verify
