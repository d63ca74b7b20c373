#include "verify/obligations.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "core/error.h"
#include "verify/riccati.h"

namespace mcv::verify {
namespace {

// Sample counts are kept small (200-300) so the suite stays fast; the bound scales as ln(1/beta)/N.
SamplingSettings small_sampling(std::uint64_t seed = 1, std::size_t N = 200) {
  SamplingSettings s;
  s.samples = N;
  s.seed = seed;
  s.beta = 1e-3;
  s.threads = 2;
  return s;
}

Eigen::MatrixXd M(int r, int c, std::initializer_list<double> v) {
  Eigen::MatrixXd m(r, c);
  auto it = v.begin();
  for (int i = 0; i < r; ++i)
    for (int j = 0; j < c; ++j) m(i, j) = *it++;
  return m;
}

TEST(Obligations, RiccatiCertifiedForDoubleIntegratorAndRefutedWhenTampered) {
  const Eigen::MatrixXd A = M(2, 2, {0, 1, 0, 0}), B = M(2, 1, {0, 1});
  const Eigen::MatrixXd Q = Eigen::MatrixXd::Identity(2, 2), R = M(1, 1, {1});
  RiccatiResult res = solve_care(A, B, Q, R);
  ASSERT_EQ(res.status, RiccatiStatus::kSolved) << res.message;
  const Obligation ok = check_riccati(RiccatiKind::kContinuous, A, B, Q, R, Eigen::MatrixXd(), res);
  EXPECT_EQ(ok.status, ObligationStatus::kCertified) << ok.message;
  EXPECT_LE(ok.evidence["residual_rel"].get<double>(), 1e-12);
  for (const char* key : {"A", "B", "Q", "R", "S", "X", "K", "closed_loop_eigenvalues"})
    EXPECT_TRUE(ok.evidence.contains(key)) << key;
  res.X(0, 0) *= 1.1;  // no longer a solution
  const Obligation bad = check_riccati(RiccatiKind::kContinuous, A, B, Q, R, Eigen::MatrixXd(), res);
  EXPECT_EQ(bad.status, ObligationStatus::kRefuted);
  EXPECT_NE(bad.message.find("relative residual"), std::string::npos) << bad.message;
}

TEST(Obligations, ModelStabilityStableAndUnstable) {
  const Eigen::MatrixXd A = M(2, 2, {0, 1, 0, 0}), B = M(2, 1, {0, 1});
  const Obligation s = check_model_stability(RiccatiKind::kContinuous, A, B, M(1, 2, {1, 1.5}), 0.1);
  EXPECT_EQ(s.status, ObligationStatus::kCertified) << s.message;
  const Obligation u = check_model_stability(RiccatiKind::kContinuous, A, B, M(1, 2, {-1, 0.5}));
  EXPECT_EQ(u.status, ObligationStatus::kRefuted);
  ASSERT_TRUE(u.counterexample.has_value());
  EXPECT_GT(u.counterexample->value, 0.0);  // the real part of the unstable eigenvalue
  const Obligation d = check_model_stability(RiccatiKind::kDiscrete, M(1, 1, {1.2}), M(1, 1, {1}), M(1, 1, {0.1}));
  EXPECT_EQ(d.status, ObligationStatus::kRefuted);  // |1.1| >= 1
}

TEST(Obligations, PlantStabilityOfStableAndUnstableLinearLoops) {
  auto stable = make_linear_continuous_loop(M(2, 2, {0, 1, -2, -3}));
  EXPECT_EQ(check_plant_stability(*stable, Eigen::Vector2d::Zero()).status, ObligationStatus::kCertified);
  auto unstable = make_linear_continuous_loop(M(2, 2, {0, 1, 2, -1}));
  const Obligation u = check_plant_stability(*unstable, Eigen::Vector2d::Zero());
  EXPECT_EQ(u.status, ObligationStatus::kRefuted);
  ASSERT_TRUE(u.counterexample.has_value());
  EXPECT_NEAR(u.counterexample->value, 1.0, 1e-8);  // eigenvalues 1 and -2
  // Not an equilibrium: inconclusive, with the reason.
  const Obligation ne = check_plant_stability(*stable, Eigen::Vector2d(1, 0));
  EXPECT_EQ(ne.status, ObligationStatus::kInconclusive);
  EXPECT_NE(ne.message.find("not an equilibrium"), std::string::npos);
}

// x'' = u with u = -x - x' sampled every T: continuous poles stable for any T, but the ZOH map has spectral
// radius 0.79 at T = 0.5 and 5 at T = 3 (A_d - B_d K with A_d = [[1, T], [0, 1]], B_d = [T^2/2, T]).
TEST(Obligations, SlowZeroOrderHoldSamplingDestabilisesAStableLoop) {
  const Eigen::MatrixXd A = M(2, 2, {0, 1, 0, 0}), B = M(2, 1, {0, 1}), K = M(1, 2, {1, 1});
  auto fast = make_linear_sampled_data_loop(A, B, K, 0.5);
  const Obligation f = check_plant_stability(*fast, Eigen::Vector2d::Zero());
  EXPECT_EQ(f.status, ObligationStatus::kCertified) << f.message;
  EXPECT_NEAR(f.evidence["sampled_data"]["spectral_radius"].get<double>(), std::sqrt(0.625), 1e-8);
  auto slow = make_linear_sampled_data_loop(A, B, K, 3.0);
  const Obligation s = check_plant_stability(*slow, Eigen::Vector2d::Zero());
  EXPECT_EQ(s.status, ObligationStatus::kRefuted);
  EXPECT_LT(s.evidence["continuous"]["spectral_abscissa"].get<double>(), 0.0);
  EXPECT_NEAR(s.evidence["sampled_data"]["spectral_radius"].get<double>(), 5.0, 1e-7);
  EXPECT_NE(s.message.find("sampled-data"), std::string::npos) << s.message;
  EXPECT_EQ(s.message.find("continuous closed loop"), std::string::npos) << s.message;
}

// Inverted pendulum theta'' = (g/l) sin(theta) - b theta' + u / (m l^2) under LQR on its linearization, with
// the torque saturated at u_max. Holding the pendulum at theta needs m g l sin(theta) <= u_max, so with
// u_max = 5 (m = l = 1) no state beyond asin(5 / 9.81) = 0.53 rad can be recovered.
struct Pendulum {
  double g = 9.81, b = 0.1, u_max = 5.0;
  Eigen::MatrixXd K;
  Pendulum() {
    const Eigen::MatrixXd A = M(2, 2, {0, 1, 9.81, -0.1}), B = M(2, 1, {0, 1});
    const RiccatiResult r = solve_care(A, B, Eigen::MatrixXd::Identity(2, 2), M(1, 1, {0.1}));
    K = r.K;
  }
  std::unique_ptr<ClosedLoop> loop() const {
    const Pendulum p = *this;
    return make_continuous_loop(2, [p](double, const double* x, double* y) {
      const double u = std::clamp(-(p.K(0, 0) * x[0] + p.K(0, 1) * x[1]), -p.u_max, p.u_max);
      y[0] = x[1];
      y[1] = p.g * std::sin(x[0]) - p.b * x[1] + u;
    });
  }
};

TEST(Obligations, RegionOfAttractionOfSaturatedLqrPendulum) {
  const Pendulum p;
  auto loop = p.loop();
  RoaOptions o;
  o.sampling = small_sampling(3, 200);
  o.level_samples = 300;
  o.horizon = 10.0;
  auto small = make_box(Eigen::Vector2d(-0.2, -0.2), Eigen::Vector2d(0.2, 0.2));
  const Obligation ok = check_region_of_attraction(*loop, Eigen::Vector2d::Zero(), *small, o);
  EXPECT_EQ(ok.status, ObligationStatus::kCertified) << ok.message;
  EXPECT_GT(ok.evidence["level"].get<double>(), 0.0);
  EXPECT_EQ(ok.evidence["trajectory_statistics"]["passed"].get<std::size_t>(), 200u);

  auto large = make_box(Eigen::Vector2d(-1.5, -0.5), Eigen::Vector2d(1.5, 0.5));
  const Obligation bad = check_region_of_attraction(*loop, Eigen::Vector2d::Zero(), *large, o);
  ASSERT_EQ(bad.status, ObligationStatus::kRefuted) << bad.message;
  ASSERT_TRUE(bad.counterexample.has_value());
  // The counterexample starts beyond the recoverable angle and really does not come back.
  EXPECT_GT(std::abs(bad.counterexample->initial_state[0]), std::asin(5.0 / 9.81) - 0.3);
  auto check_loop = p.loop();
  static const std::vector<Event> kNone;
  TrajectoryIntegrator integ(*check_loop, kNone, {});
  const TrajectoryResult r = integ.run(bad.counterexample->initial_state, 0.0, 10.0);
  EXPECT_GT(std::abs(r.x_end[0]), 0.5);
}

// The same pendulum with the LQR sampled every 20 ms (zero-order hold): the Lyapunov function comes from the
// one-period map and its decrease is checked on one-period integrations.
TEST(Obligations, RegionOfAttractionOfSampledDataPendulum) {
  const Pendulum p;
  auto loop = make_sampled_data_loop(
      2, 1, 0.02,
      [p](double, const double* x, const double* u, double* y) {
        y[0] = x[1];
        y[1] = p.g * std::sin(x[0]) - p.b * x[1] + u[0];
      },
      [p](double, const double* x, double* u) {
        u[0] = std::clamp(-(p.K(0, 0) * x[0] + p.K(0, 1) * x[1]), -p.u_max, p.u_max);
      });
  RoaOptions o;
  o.sampling = small_sampling(6, 100);
  o.level_samples = 200;
  o.directions = 64;
  o.horizon = 4.0;
  auto small = make_box(Eigen::Vector2d(-0.2, -0.2), Eigen::Vector2d(0.2, 0.2));
  const Obligation ok = check_region_of_attraction(*loop, Eigen::Vector2d::Zero(), *small, o);
  EXPECT_EQ(ok.status, ObligationStatus::kCertified) << ok.message;
  EXPECT_LT(ok.evidence["linearization"]["spectral_radius"].get<double>(), 1.0);
  auto large = make_box(Eigen::Vector2d(-1.5, -0.5), Eigen::Vector2d(1.5, 0.5));
  EXPECT_EQ(check_region_of_attraction(*loop, Eigen::Vector2d::Zero(), *large, o).status, ObligationStatus::kRefuted);
}

// Double integrator p'' = u heading for an obstacle at p = 1. Energy-function index with d = 1 - p,
// d_dot = -v, d_min = 0.2, n = 1, k = 0.5: phi = d_min - d - k d_dot = p - 0.8 + 0.5 v.
double phi_di(const double* x) { return x[0] - 0.8 + 0.5 * x[1]; }
ScalarFunction phi_function() {
  ScalarFunction f;
  f.dimension = 2;
  f.value = phi_di;
  f.gradient = [](const double*, double* g) {
    g[0] = 1.0;
    g[1] = 0.5;
  };
  return f;
}

// Filter: u = min(1, u_safe) with phi_dot = v + 0.5 u <= -eta - lambda phi (eta = 0.1, lambda = 2).
std::unique_ptr<ClosedLoop> double_integrator(bool filtered) {
  return make_continuous_loop(2, [filtered](double, const double* x, double* y) {
    double u = 1.0;
    if (filtered) u = std::min(u, 2.0 * (-0.1 - 2.0 * phi_di(x) - x[1]));
    y[0] = x[1];
    y[1] = u;
  });
}

InvarianceOptions invariance_options() {
  InvarianceOptions o;
  o.sampling = small_sampling(5, 300);
  o.horizon = 5.0;
  o.integrator.rtol = 1e-9;
  o.integrator.atol = 1e-11;
  return o;
}

TEST(Obligations, SafetyFilterKeepsTheEnergyIndexInvariant) {
  auto loop = double_integrator(true);
  auto region = make_box(Eigen::Vector2d(-1, -1), Eigen::Vector2d(1, 1));
  const Obligation ob = check_safety_invariance(*loop, phi_function(), *region, invariance_options());
  EXPECT_EQ(ob.status, ObligationStatus::kCertified) << ob.message;
  EXPECT_GT(ob.evidence["boundary_samples"].get<std::size_t>(), 100u);
  EXPECT_NEAR(ob.evidence["statistics"]["epsilon"].get<double>(), std::log(1e3) / 300.0, 1e-15);
}

TEST(Obligations, WithoutTheFilterTheViolationIsTimedByRootFinding) {
  auto loop = double_integrator(false);
  auto region = make_box(Eigen::Vector2d(-1, -1), Eigen::Vector2d(1, 1));
  const Obligation ob = check_safety_invariance(*loop, phi_function(), *region, invariance_options());
  ASSERT_EQ(ob.status, ObligationStatus::kRefuted) << ob.message;
  ASSERT_TRUE(ob.counterexample.has_value());
  const Counterexample& c = *ob.counterexample;
  // Analytic crossing with u = 1: phi(t) = t^2/2 + (v0 + 0.5) t + phi0 = 0.
  const double p0 = c.initial_state[0], v0 = c.initial_state[1];
  const double phi0 = p0 - 0.8 + 0.5 * v0, bq = v0 + 0.5;
  const double t_star = -bq + std::sqrt(bq * bq - 2.0 * phi0);
  // Root tolerance ~1e-14 in time plus state error (rtol 1e-9) / phi_dot at the crossing.
  const double phidot = t_star + bq;
  EXPECT_NEAR(c.time, t_star, 1e-7 / std::max(phidot, 1e-3)) << "phi0 " << phi0;
  EXPECT_NEAR(c.value, 0.0, 1e-7);
}

TEST(Obligations, UnsafeAvoidanceAndSignConditions) {
  auto unsafe = make_box(Eigen::Vector2d(1, -5), Eigen::Vector2d(3, 5));
  auto initial = make_box(Eigen::Vector2d(-0.5, -0.2), Eigen::Vector2d(0, 0.2));
  const InvarianceOptions o = invariance_options();
  EXPECT_EQ(check_unsafe_avoidance(*double_integrator(true), *initial, *unsafe, o).status, ObligationStatus::kCertified);
  const Obligation hit = check_unsafe_avoidance(*double_integrator(false), *initial, *unsafe, o);
  ASSERT_EQ(hit.status, ObligationStatus::kRefuted);
  EXPECT_NEAR(hit.counterexample->state[0], 1.0, 1e-7);  // entered through the face p = 1
  const ScalarFunction phi = phi_function();
  EXPECT_EQ(check_sign_on_set("init", *initial, phi, SignCondition::kNonPositive, o.sampling).status,
            ObligationStatus::kCertified);
  EXPECT_EQ(check_sign_on_set("unsafe", *unsafe, phi, SignCondition::kPositive, o.sampling).status,
            ObligationStatus::kRefuted);  // phi <= 0 at p = 1, v < -0.4
}

TEST(Obligations, SafetyFeasibilityUnderInputLimits) {
  ControlAffineModel m{2, 1, [](const double* x, double* f, double* g) {
                         f[0] = x[1];
                         f[1] = 0.0;
                         g[0] = 0.0;
                         g[1] = 1.0;
                       }};
  FeasibilityOptions o;
  o.sampling = small_sampling(2, 200);
  o.eta = 0.1;
  // 0.5 u <= -0.1 - v is feasible with |u| <= 1 iff v <= 0.4.
  auto slow = make_box(Eigen::Vector2d(-1, -1), Eigen::Vector2d(2, 0.35));
  const Eigen::VectorXd lo = Eigen::VectorXd::Constant(1, -1), hi = Eigen::VectorXd::Constant(1, 1);
  EXPECT_EQ(check_safety_feasibility(m, phi_function(), *slow, lo, hi, o).status, ObligationStatus::kCertified);
  auto fast = make_box(Eigen::Vector2d(-1, -1), Eigen::Vector2d(2, 1));
  const Obligation bad = check_safety_feasibility(m, phi_function(), *fast, lo, hi, o);
  ASSERT_EQ(bad.status, ObligationStatus::kRefuted);
  EXPECT_GT(bad.counterexample->initial_state[1], 0.4);
  EXPECT_LT(bad.counterexample->value, 0.0);
}

TEST(Obligations, ModelFidelityCatchesASignError) {
  auto model = make_linear_continuous_loop(M(1, 1, {-1.0}));
  auto good_plant = make_linear_continuous_loop(M(2, 2, {-1.0, 0.0, 0.0, -5.0}));  // task state = x0
  auto bad_plant = make_linear_continuous_loop(M(2, 2, {1.0, 0.0, 0.0, -5.0}));    // sign error
  FidelityMaps maps{[](const double* z, double* x) {
                      x[0] = z[0];
                      x[1] = 0.3;
                    },
                    [](const double* x, double* z) { z[0] = x[0]; }};
  FidelityOptions o;
  o.sampling = small_sampling(4, 50);
  auto set = make_box(Eigen::VectorXd::Constant(1, -1), Eigen::VectorXd::Constant(1, 1));
  const Obligation ok = check_model_fidelity(*model, *good_plant, maps, *set, o);
  EXPECT_EQ(ok.status, ObligationStatus::kCertified) << ok.message;
  EXPECT_LE(ok.evidence["max_normalized_error"].get<double>(), 1e-4);
  const Obligation bad = check_model_fidelity(*model, *bad_plant, maps, *set, o);
  EXPECT_EQ(bad.status, ObligationStatus::kRefuted);
  EXPECT_GT(bad.counterexample->value, 0.5);
}

TEST(Obligations, InterfaceNamesTheBrokenPortOrConverter) {
  std::vector<PortWiring> ports{{"task.x", true, 4, 1, 4, 1}};
  std::vector<ConverterCheck> convs{
      {"to_pose", 6, 1, [](const Eigen::VectorXd& y) { return Eigen::MatrixXd(Eigen::VectorXd::Constant(6, y.sum())); },
       {Eigen::Vector2d(1, 2), Eigen::Vector2d(0, 0)}}};
  EXPECT_EQ(check_interface(ports, convs).status, ObligationStatus::kCertified);
  ports.push_back({"tracking.v", false, 3, 1, 0, 0});
  Obligation o = check_interface(ports, convs);
  EXPECT_EQ(o.status, ObligationStatus::kRefuted);
  EXPECT_NE(o.message.find("tracking.v: not wired"), std::string::npos) << o.message;
  ports.pop_back();
  convs.push_back({"bad_log", 1, 1, [](const Eigen::VectorXd& y) { return Eigen::MatrixXd::Constant(1, 1, std::log(y[0])); },
                   {Eigen::VectorXd::Constant(1, 2.0), Eigen::VectorXd::Constant(1, -1.0)}});
  o = check_interface(ports, convs);
  EXPECT_EQ(o.status, ObligationStatus::kRefuted);
  EXPECT_NE(o.message.find("bad_log: non-finite output on sample input 1"), std::string::npos) << o.message;
  ASSERT_TRUE(o.counterexample.has_value());
  EXPECT_EQ(o.counterexample->initial_state[0], -1.0);
}

TEST(Obligations, StatusNamesAndCombination) {
  EXPECT_EQ(obligation_status_from_string("refuted", "x"), ObligationStatus::kRefuted);
  EXPECT_THROW(obligation_status_from_string("ok", "x"), InputError);
  EXPECT_EQ(combine(ObligationStatus::kCertified, ObligationStatus::kInconclusive), ObligationStatus::kInconclusive);
  EXPECT_EQ(combine(ObligationStatus::kRefuted, ObligationStatus::kInconclusive), ObligationStatus::kRefuted);
  EXPECT_EQ(exit_code_of(ObligationStatus::kInconclusive), 3);
}

}  // namespace
}  // namespace mcv::verify
