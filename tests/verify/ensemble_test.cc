#include "verify/ensemble.h"

#include <gtest/gtest.h>

#include <cmath>

#include <atomic>
#include <csignal>

#include "core/error.h"
#include "core/interrupt.h"

namespace mcv::verify {
namespace {

std::unique_ptr<ClosedLoop> decay_loop() {
  return make_continuous_loop(1, [](double, const double* x, double* y) { y[0] = -x[0]; });
}

// Endpoint error of CVODE at rtol 1e-9 on x' = -x over [0, 2]: a few times rtol.
constexpr double kEndpointTol = 1e-7;

TEST(Ensemble, EveryMethodIntegratesExponentialDecay) {
  auto loop = decay_loop();
  for (IntegratorMethod m : {IntegratorMethod::kAdams, IntegratorMethod::kBdfDense, IntegratorMethod::kBdfKlu}) {
    IntegratorOptions o;
    o.method = m;
    o.rtol = 1e-9;
    o.atol = 1e-12;
    TrajectoryIntegrator integ(*loop, {}, o);
    for (double x0 : {1.0, -3.0}) {  // the CVODE memory is reused through CVodeReInit
      const TrajectoryResult r = integ.run(Eigen::VectorXd::Constant(1, x0), 0.0, 2.0, {0.5, 2.0});
      ASSERT_EQ(r.status, TrajectoryStatus::kCompleted) << to_string(m) << ": " << r.message;
      EXPECT_NEAR(r.x_end[0], x0 * std::exp(-2.0), kEndpointTol * std::abs(x0)) << to_string(m);
      EXPECT_NEAR(r.recorded(0, 0), x0 * std::exp(-0.5), kEndpointTol * std::abs(x0)) << to_string(m);
      EXPECT_GT(r.steps, 0);
    }
  }
}

TEST(Ensemble, RootFindingTimesTheEventExactly) {
  // x' = v, v' = 1 from (0, 0): x = t^2 / 2 reaches 0.5 at t = 1.
  auto loop = make_continuous_loop(2, [](double, const double* x, double* y) {
    y[0] = x[1];
    y[1] = 1.0;
  });
  std::vector<Event> events{{"x > 0.5", [](double, const double* x) { return x[0] - 0.5; }}};
  IntegratorOptions o;
  o.rtol = 1e-10;
  o.atol = 1e-12;
  TrajectoryIntegrator integ(*loop, events, o);
  const TrajectoryResult r = integ.run(Eigen::Vector2d::Zero(), 0.0, 5.0);
  ASSERT_EQ(r.status, TrajectoryStatus::kEvent);
  EXPECT_EQ(r.event, 0);
  EXPECT_NEAR(r.t_end, 1.0, 1e-8);
  EXPECT_NEAR(r.x_end[0], 0.5, 1e-8);
}

TEST(Ensemble, EventActiveAtTheStartFiresImmediately) {
  auto loop = decay_loop();
  std::vector<Event> events{{"x > 1", [](double, const double* x) { return x[0] - 1.0; }}};
  TrajectoryIntegrator integ(*loop, events, {});
  const TrajectoryResult r = integ.run(Eigen::VectorXd::Constant(1, 2.0), 0.0, 1.0);
  EXPECT_EQ(r.status, TrajectoryStatus::kEvent);
  EXPECT_EQ(r.t_end, 0.0);
}

TEST(Ensemble, SampledDataHoldsTheInputOverEachPeriod) {
  // x' = u, u = -k x at ticks: x_{j+1} = (1 - k T) x_j exactly.
  Eigen::MatrixXd A(1, 1), B(1, 1), K(1, 1);
  A << 0;
  B << 1;
  K << 3;
  const double T = 0.1;
  auto loop = make_linear_sampled_data_loop(A, B, K, T);
  IntegratorOptions o;
  o.rtol = 1e-10;
  o.atol = 1e-13;
  TrajectoryIntegrator integ(*loop, {}, o);
  const TrajectoryResult r = integ.run(Eigen::VectorXd::Constant(1, 1.0), 0.0, 2.0);
  ASSERT_EQ(r.status, TrajectoryStatus::kCompleted) << r.message;
  EXPECT_NEAR(r.x_end[0], std::pow(1.0 - 3.0 * T, 20), 1e-9);
}

TEST(Ensemble, DiscreteLoopChecksEventsAfterEachStep) {
  Eigen::MatrixXd A(1, 1);
  A << 2.0;
  auto loop = make_linear_discrete_loop(A, 0.5);
  std::vector<Event> events{{"x > 10", [](double, const double* x) { return x[0] - 10.0; }}};
  TrajectoryIntegrator integ(*loop, events, {});
  const TrajectoryResult r = integ.run(Eigen::VectorXd::Constant(1, 1.0), 0.0, 10.0);
  ASSERT_EQ(r.status, TrajectoryStatus::kEvent);
  EXPECT_DOUBLE_EQ(r.x_end[0], 16.0);
  EXPECT_DOUBLE_EQ(r.t_end, 2.0);  // 4 steps of 0.5
}

TEST(Ensemble, FiniteTimeBlowUpIsAFailureWithReadableText) {
  auto loop = make_continuous_loop(1, [](double, const double* x, double* y) { y[0] = x[0] * x[0]; });
  IntegratorOptions o;
  o.max_steps = 2000;
  TrajectoryIntegrator integ(*loop, {}, o);
  const TrajectoryResult r = integ.run(Eigen::VectorXd::Constant(1, 1.0), 0.0, 2.0);  // blows up at t = 1
  ASSERT_EQ(r.status, TrajectoryStatus::kFailed);
  EXPECT_NE(r.code, CvodeCode::kSuccess);
  EXPECT_FALSE(r.message.empty());
  EXPECT_LT(r.t_end, 1.0 + 1e-6);
}

Eigen::MatrixXd spread_states(int N) {
  Eigen::MatrixXd X(2, N);
  for (int i = 0; i < N; ++i) X.col(i) << std::sin(0.37 * i), std::cos(1.3 * i);
  return X;
}

TEST(Ensemble, ResultsAreIdenticalForOneAndTwoThreads) {
  auto loop = make_continuous_loop(2, [](double, const double* x, double* y) {
    y[0] = x[1];
    y[1] = -std::sin(x[0]) - 0.2 * x[1] + 0.1 * x[0] * x[0];
  });
  std::vector<Event> events{{"x0 > 0.9", [](double, const double* x) { return x[0] - 0.9; }}};
  const Eigen::MatrixXd X = spread_states(64);
  EnsembleOptions o;
  o.horizon = 5.0;
  o.threads = 1;
  const EnsembleResult a = integrate_ensemble(*loop, X, events, o);
  o.threads = 2;
  const EnsembleResult b = integrate_ensemble(*loop, X, events, o);
  EXPECT_EQ(b.threads, 2);
  ASSERT_EQ(a.trajectories.size(), b.trajectories.size());
  EXPECT_GT(a.events, 0u);
  EXPECT_GT(a.completed, 0u);
  for (std::size_t i = 0; i < a.trajectories.size(); ++i) {
    EXPECT_EQ(a.trajectories[i].status, b.trajectories[i].status);
    EXPECT_EQ(a.trajectories[i].t_end, b.trajectories[i].t_end);  // bitwise
    EXPECT_EQ(a.trajectories[i].x_end, b.trajectories[i].x_end);
  }
}

TEST(Ensemble, EarlyExitReportsTheLowestIndexDeterministically) {
  auto loop = decay_loop();
  std::vector<Event> events{{"x > 0.5", [](double, const double* x) { return x[0] - 0.5; }}};
  Eigen::MatrixXd X = Eigen::MatrixXd::Constant(1, 40, 0.1);
  X(0, 17) = 0.9;  // violates at t = 0
  X(0, 30) = 0.8;
  EnsembleOptions o;
  o.horizon = 1.0;
  o.stop_at_first_event = true;
  for (int threads : {1, 2}) {
    o.threads = threads;
    const EnsembleResult r = integrate_ensemble(*loop, X, events, o);
    ASSERT_TRUE(r.first_event.has_value());
    EXPECT_EQ(*r.first_event, 17u);
    EXPECT_EQ(r.events, 1u);
    EXPECT_EQ(r.completed, 17u);
    EXPECT_EQ(r.skipped, 22u);
  }
}

TEST(Ensemble, ParallelForRethrowsTheLowestIndexError) {
  try {
    parallel_for(100, 2, {}, [](int, std::size_t i) {
      if (i == 42 || i == 77) throw InputError("bad " + std::to_string(i));
    });
    FAIL() << "expected an exception";
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "bad 42");
  }
}

TEST(Ensemble, InterruptionStopsSamplesAndIntegrations) {
  // parallel_for: a request during the loop stops every worker at its next sample and throws Interrupted.
  std::atomic<int> ran{0};
  try {
    parallel_for(1000, 2, {}, [&](int, std::size_t i) {
      ++ran;
      if (i == 10) request_interrupt(SIGINT);
    });
    FAIL() << "expected Interrupted";
  } catch (const Interrupted& e) {
    EXPECT_STREQ(e.what(), "interrupted by SIGINT during a sampled computation");
  }
  EXPECT_LT(ran.load(), 1000);
  clear_interrupt();
  // CVODE: the right-hand side refuses to go on (it never throws through CVODE), and run() throws, rather than
  // reporting a failed trajectory.
  auto loop = make_continuous_loop(1, [](double t, const double* x, double* y) {
    if (t > 1.0) request_interrupt(SIGTERM);
    y[0] = -x[0];
  });
  TrajectoryIntegrator integ(*loop, {}, {});
  try {
    integ.run(Eigen::VectorXd::Constant(1, 1.0), 0.0, 1e3);
    FAIL() << "expected Interrupted";
  } catch (const Interrupted& e) {
    EXPECT_STREQ(e.what(), "interrupted by SIGTERM during a CVODE integration");
  }
  clear_interrupt();
  EXPECT_EQ(integ.run(Eigen::VectorXd::Constant(1, 1.0), 0.0, 0.5).status, TrajectoryStatus::kCompleted);
}

TEST(Ensemble, RejectsBadOptions) {
  auto loop = decay_loop();
  IntegratorOptions o;
  o.rtol = -1;
  EXPECT_THROW(TrajectoryIntegrator(*loop, {}, o), InputError);
  TrajectoryIntegrator integ(*loop, {}, {});
  EXPECT_THROW(integ.run(Eigen::Vector2d::Zero(), 0.0, 1.0), InputError);
  EXPECT_THROW(integ.run(Eigen::VectorXd::Zero(1), 1.0, 0.5), InputError);
  EXPECT_THROW(integrator_method_from_string("rk4", "spec"), InputError);
}

}  // namespace
}  // namespace mcv::verify
