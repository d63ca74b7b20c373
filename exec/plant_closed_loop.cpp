#include "exec/plant_closed_loop.h"

#include <chrono>
#include <cmath>
#include <complex>
#include <vector>
#include <limits>
#include <sstream>
#include <utility>

#include "core/error.h"
#include "core/io.h"

namespace mcv::exec {
namespace {

class PlantClosedLoop final : public verify::ClosedLoop {
 public:
  PlantClosedLoop(std::shared_ptr<const ControlSystem> system, const models::PlantSpec& spec,
                  const PlantLoopOptions& options)
      : system_(std::move(system)),
        spec_(spec),
        options_(options),
        plant_(std::make_unique<models::Plant>(spec_)),
        ws_(system_->make_workspace()),
        state_(system_->initial_state()) {
    nq_ = plant_->nq();
    n_arm_ = plant_->n_arm();
    require(system_->n_arm() == n_arm_, "make_plant_closed_loop: the control system outputs " +
                                            std::to_string(system_->n_arm()) + " torques, the plant has " +
                                            std::to_string(n_arm_) + " arm joints");
    q_.resize(nq_);
    qdot_.resize(nq_);
    tau_.resize(n_arm_);
    last_.resize(2 * nq_);
    if (options_.name.empty()) {
      std::ostringstream s;
      s << models::to_string(spec_.arm) << " plant loop (" << verify::to_string(options_.time_model)
        << ", T = " << options_.control_period << " s)";
      options_.name = s.str();
    }
  }

  verify::TimeModel time_model() const override { return options_.time_model; }
  int state_dimension() const override { return 2 * nq_; }
  int input_dimension() const override {
    return options_.time_model == verify::TimeModel::kSampledData ? n_arm_ : 0;
  }
  double period() const override { return options_.control_period; }
  std::string name() const override { return options_.name; }

  void rhs(double t, const double* x, const double* u, double* xdot) override {
    if (options_.time_model != verify::TimeModel::kSampledData)
      throw std::logic_error("PlantClosedLoop::rhs called on a discrete loop");
    if (!load(t, x)) return fill_nan(xdot, 2 * nq_);
    for (int i = 0; i < n_arm_; ++i) tau_[i] = u[i];
    if (!tau_.allFinite()) return fill_nan(xdot, 2 * nq_);
    const Eigen::VectorXd qddot = plant_->forward_dynamics(tau_);
    for (int i = 0; i < nq_; ++i) {
      xdot[i] = qdot_[i];
      xdot[nq_ + i] = qddot[i];
    }
  }

  void control(double t, const double* x, double* u) override {
    if (options_.time_model != verify::TimeModel::kSampledData)
      throw std::logic_error("PlantClosedLoop::control called on a discrete loop");
    if (!load(t, x)) return fill_nan(u, n_arm_);
    const ControlStep s = system_->step(plant_->measurements(), state_, ws_);
    for (int i = 0; i < n_arm_; ++i) u[i] = s.tau[i];
  }

  void step(double t, const double* x, double* x_next) override {
    if (options_.time_model != verify::TimeModel::kDiscrete)
      throw std::logic_error("PlantClosedLoop::step called on a sampled-data loop");
    // Called at exactly the state (and, to rounding, the time) where the previous step ended, as when a
    // trajectory is iterated: continue the integrator with its step-size history, as the executor does.
    bool continuing = has_last_ && std::abs(t - plant_->time()) <= 1e-9 * options_.control_period;
    for (int i = 0; continuing && i < 2 * nq_; ++i) continuing = x[i] == last_[i];
    if (!continuing && !load(t, x)) return fill_nan(x_next, 2 * nq_);
    has_last_ = false;
    // What one executor tick does (exec/executor.cpp): read, compute, hold, integrate to the next tick.
    const ControlStep s = system_->step(plant_->measurements(), state_, ws_);
    try {
      plant_->advance(s.tau, t + options_.control_period);
    } catch (const NumericalError&) {
      return fill_nan(x_next, 2 * nq_);
    }
    const Eigen::VectorXd q = plant_->q(), qdot = plant_->qdot();
    for (int i = 0; i < nq_; ++i) {
      x_next[i] = q[i];
      x_next[nq_ + i] = qdot[i];
    }
    last_ << q, qdot;
    has_last_ = last_.allFinite();
  }

  std::unique_ptr<verify::ClosedLoop> clone() const override {
    return std::make_unique<PlantClosedLoop>(system_, spec_, options_);
  }

 private:
  static void fill_nan(double* y, int n) {
    for (int i = 0; i < n; ++i) y[i] = std::numeric_limits<double>::quiet_NaN();
  }

  // Puts the worker's plant at (t, x); false when x is not finite.
  bool load(double t, const double* x) {
    for (int i = 0; i < nq_; ++i) {
      q_[i] = x[i];
      qdot_[i] = x[nq_ + i];
    }
    has_last_ = false;
    if (!q_.allFinite() || !qdot_.allFinite() || !std::isfinite(t)) return false;
    plant_->set_time(t);
    plant_->set_q(q_);
    plant_->set_qdot(qdot_);
    return true;
  }

  std::shared_ptr<const ControlSystem> system_;
  models::PlantSpec spec_;
  PlantLoopOptions options_;
  std::unique_ptr<models::Plant> plant_;
  ControlSystem::Workspace ws_;
  ControlSystemState state_;  // empty: stateless systems only (checked by make_plant_closed_loop)
  int nq_ = 0, n_arm_ = 0;
  Eigen::VectorXd q_, qdot_, tau_;
  Eigen::VectorXd last_;   // 2 nq: the state the last step() ended at (valid when has_last_)
  bool has_last_ = false;
};

}  // namespace

std::unique_ptr<verify::ClosedLoop> make_plant_closed_loop(std::shared_ptr<const ControlSystem> system,
                                                           const models::PlantSpec& spec,
                                                           const PlantLoopOptions& options) {
  require(system != nullptr, "make_plant_closed_loop: argument \"system\" is null");
  require(options.time_model != verify::TimeModel::kContinuous,
          "make_plant_closed_loop: option \"time_model\" must be sampled_data or discrete (a robot's control "
          "loop is sampled), got continuous");
  require(std::isfinite(options.control_period) && options.control_period > 0.0,
          "make_plant_closed_loop: option \"control_period\" must be positive and finite, got " +
              std::to_string(options.control_period));
  const ControlSystemState s0 = system->initial_state();
  if (system->task_controller() != nullptr && s0.task.size() > 0)
    throw InputError("make_plant_closed_loop: the task controller \"" + system->task_controller()->info().name +
                     "\" has an internal state of size " + std::to_string(s0.task.size()) +
                     "; only stateless control systems are supported (the state x is [q; qdot])");
  if (s0.tracking.size() > 0)
    throw InputError("make_plant_closed_loop: the tracking controller \"" +
                     system->tracking_controller().info().name + "\" has an internal state of size " +
                     std::to_string(s0.tracking.size()) +
                     "; only stateless control systems are supported (the state x is [q; qdot])");
  auto loop = std::make_unique<PlantClosedLoop>(std::move(system), spec, options);
  return loop;
}

Eigen::VectorXd plant_loop_state(const models::Plant& plant) {
  Eigen::VectorXd x(2 * plant.nq());
  x << plant.q(), plant.qdot();
  return x;
}

Eigen::VectorXd plant_loop_state(const Eigen::VectorXd& q) {
  require(q.size() > 0, "plant_loop_state: argument \"q\" is empty");
  Eigen::VectorXd x = Eigen::VectorXd::Zero(2 * q.size());
  x.head(q.size()) = q;
  return x;
}

}  // namespace mcv::exec
