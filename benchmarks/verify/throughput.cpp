// Certification throughput of the ensemble engine (verify/ensemble.h): trajectories per second for a 4-state
// nonlinear closed loop over T = 10 s, with 1 and 2 threads, against a plain fixed-step RK4 loop whose step is
// chosen in the same run so that its endpoint error (against a tight CVODE reference) matches CVODE's.
//
// The loop: a cart-pole (cart 1 kg, pole 0.1 kg, half-length 0.5 m, theta from upright) under LQR on its
// central-difference linearization, |u| <= 20 N, with one event (root finding) on a safety index
// phi = cart position^2 - 2.25 (cart must stay within 1.5 m), as in a certification run.
// Variants: C++ right-hand side; the same loop written as expressions (lang tape, via an invariance spec).
// Usage: bench_verify_throughput [N] [repeats]

#include <time.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "verify/ensemble.h"
#include "verify/invariance_spec.h"
#include "verify/linearize.h"
#include "verify/riccati.h"
#include "verify/sampling.h"

namespace {

using namespace mcv::verify;

constexpr double kM = 1.0, kMp = 0.1, kL = 0.5, kG = 9.81, kUmax = 20.0, kHorizon = 10.0;

void cartpole(const double* x, double u, double* xd) {
  const double th = x[1], thd = x[3];
  const double s = std::sin(th), c = std::cos(th), mt = kM + kMp;
  const double tmp = (u + kMp * kL * thd * thd * s) / mt;
  const double thdd = (kG * s - c * tmp) / (kL * (4.0 / 3.0 - kMp * c * c / mt));
  xd[0] = x[2];
  xd[1] = thd;
  xd[2] = tmp - kMp * kL * thdd * c / mt;
  xd[3] = thdd;
}

struct Gain {
  double k[4];
};

double control(const Gain& K, const double* x) {
  const double u = -(K.k[0] * x[0] + K.k[1] * x[1] + K.k[2] * x[2] + K.k[3] * x[3]);
  return std::clamp(u, -kUmax, kUmax);
}

double cpu_seconds() {
  timespec ts;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

struct Timing {
  double wall = 1e300, cpu = 1e300;
};

template <class F>
Timing best_of(int repeats, F&& f) {
  Timing t;
  for (int r = 0; r < repeats; ++r) {
    const double c0 = cpu_seconds();
    const auto w0 = std::chrono::steady_clock::now();
    f();
    t.wall = std::min(t.wall, std::chrono::duration<double>(std::chrono::steady_clock::now() - w0).count());
    t.cpu = std::min(t.cpu, cpu_seconds() - c0);
  }
  return t;
}

// Fixed-step RK4 with the input recomputed inside (continuous feedback) and the event checked after each step.
Eigen::VectorXd rk4(const Gain& K, const Eigen::VectorXd& x0, int steps, bool* event, int record_every = 0,
                    Eigen::MatrixXd* recorded = nullptr) {
  const double h = kHorizon / steps;
  double x[4], k1[4], k2[4], k3[4], k4[4], y[4];
  for (int i = 0; i < 4; ++i) x[i] = x0[i];
  auto F = [&](const double* z, double* out) { cartpole(z, control(K, z), out); };
  *event = false;
  for (int s = 0; s < steps; ++s) {
    F(x, k1);
    for (int i = 0; i < 4; ++i) y[i] = x[i] + 0.5 * h * k1[i];
    F(y, k2);
    for (int i = 0; i < 4; ++i) y[i] = x[i] + 0.5 * h * k2[i];
    F(y, k3);
    for (int i = 0; i < 4; ++i) y[i] = x[i] + h * k3[i];
    F(y, k4);
    for (int i = 0; i < 4; ++i) x[i] += h / 6.0 * (k1[i] + 2 * k2[i] + 2 * k3[i] + k4[i]);
    if (x[0] * x[0] - 2.25 > 0.0) *event = true;
    if (record_every > 0 && (s + 1) % record_every == 0) recorded->col((s + 1) / record_every - 1) = Eigen::Map<Eigen::Vector4d>(x);
  }
  return Eigen::Map<Eigen::VectorXd>(x, 4);
}

std::string expr_spec(const Gain& K) {
  char u[512];
  std::snprintf(u, sizeof u, "clip(-(%.17g*x + %.17g*th + %.17g*xd + %.17g*thd), -20, 20)", K.k[0], K.k[1], K.k[2], K.k[3]);
  // tmp = (u + mp l thd^2 sin th) / mt;  thdd = (g sin th - cos th tmp) / (l (4/3 - mp cos^2 th / mt))
  const std::string tmp = "((u + 0.05*thd**2*sin(th))/1.1)";
  const std::string thdd = "((9.81*sin(th) - cos(th)*" + tmp + ")/(0.5*(4/3 - 0.1*cos(th)**2/1.1)))";
  return std::string(R"({"states": ["x", "th", "xd", "thd"], "inputs": ["u"],
    "dynamics": {"x": "xd", "th": "thd", "xd": ")") + tmp + " - 0.05*" + thdd + "*cos(th)/1.1" + R"(", "thd": ")" + thdd +
         R"("}, "controller": {"u": ")" + u + R"("}, "safety_index": "x**2 - 2.25",
    "initial_set": {"type": "box", "lower": [-0.5, -0.3, -0.5, -0.5], "upper": [0.5, 0.3, 0.5, 0.5]},
    "unsafe_set": {"type": "box", "lower": [1.5, -3, -5, -5], "upper": [3, 3, 5, 5]},
    "horizon": 10, "samples": 100, "beta": 1e-6, "seed": 1})";
}

}  // namespace

int main(int argc, char** argv) {
  const int N = argc > 1 ? std::atoi(argv[1]) : 4000;
  const int repeats = argc > 2 ? std::atoi(argv[2]) : 3;

  // LQR on the central-difference linearization at the upright equilibrium.
  auto open_loop = make_sampled_data_loop(
      4, 1, 1.0, [](double, const double* x, const double* u, double* xd) { cartpole(x, u[0], xd); },
      [](double, const double*, double* u) { u[0] = 0.0; });
  const SampledDataLinearization lin = linearize_sampled_data(*open_loop, Eigen::Vector4d::Zero());
  const Eigen::Matrix4d Q = Eigen::Vector4d(1, 10, 1, 1).asDiagonal();
  const RiccatiResult lqr = solve_care(lin.A_c, lin.B_c, Q, Eigen::MatrixXd::Identity(1, 1));
  if (lqr.status != RiccatiStatus::kSolved) {
    std::fprintf(stderr, "LQR failed: %s\n", lqr.message.c_str());
    return 3;
  }
  Gain K;
  for (int i = 0; i < 4; ++i) K.k[i] = lqr.K(0, i);

  auto loop = make_continuous_loop(4, [K](double, const double* x, double* xd) { cartpole(x, control(K, x), xd); });
  const mcv::verify::InvarianceSpec spec = parse_invariance_spec(mcv::Json::parse(expr_spec(K)), "bench spec");
  auto expr_loop = spec.closed_loop();
  auto box = make_box(Eigen::Vector4d(-0.5, -0.3, -0.5, -0.5), Eigen::Vector4d(0.5, 0.3, 0.5, 0.5));
  const Eigen::MatrixXd X0 = sample_set(*box, static_cast<std::size_t>(N), 1);
  const std::vector<Event> events{{"phi > 0", [](double, const double* x) { return x[0] * x[0] - 2.25; }}};

  // Accuracy: CVODE (Adams, rtol 1e-6, atol 1e-9) endpoint error against a tight reference on M samples.
  const int M = std::min(N, 200);
  EnsembleOptions ref;
  ref.horizon = kHorizon;
  ref.integrator.rtol = 1e-12;
  ref.integrator.atol = 1e-14;
  const EnsembleResult reference = integrate_ensemble(*loop, X0.leftCols(M), {}, ref);
  EnsembleOptions eo;
  eo.horizon = kHorizon;
  eo.integrator.rtol = 1e-6;
  eo.integrator.atol = 1e-9;
  const EnsembleResult coarse = integrate_ensemble(*loop, X0.leftCols(M), {}, eo);
  double cvode_err = 0.0;
  for (int i = 0; i < M; ++i)
    cvode_err = std::max(cvode_err, (coarse.trajectories[i].x_end - reference.trajectories[i].x_end).norm());
  // RK4: the fewest steps (doubling, then bisection) whose max endpoint error is <= CVODE's.
  auto rk4_err = [&](int steps) {
    double e = 0.0;
    bool ev;
    for (int i = 0; i < M; ++i) e = std::max(e, (rk4(K, X0.col(i), steps, &ev) - reference.trajectories[i].x_end).norm());
    return e;
  };
  int hi = 100;
  while (rk4_err(hi) > cvode_err && hi < 10000000) hi *= 2;
  int lo = hi / 2;
  while (hi - lo > std::max(1, hi / 50)) {
    const int mid = (lo + hi) / 2;
    (rk4_err(mid) <= cvode_err ? hi : lo) = mid;
  }
  const int rk4_steps = hi;

  // Second criterion: the largest error along the trajectory (100 times 0.1 s apart), which is what decides when
  // a root is found; RK4 steps are then multiples of 100 so that every comparison time is a step boundary.
  const int R = 100;
  ref.record_times.clear();
  for (int k = 1; k <= R; ++k) ref.record_times.push_back(kHorizon * k / R);
  EnsembleOptions eo_rec = eo;
  eo_rec.record_times = ref.record_times;
  const EnsembleResult reference_path = integrate_ensemble(*loop, X0.leftCols(M), {}, ref);
  const EnsembleResult coarse_path = integrate_ensemble(*loop, X0.leftCols(M), {}, eo_rec);
  double cvode_path_err = 0.0;
  for (int i = 0; i < M; ++i)
    cvode_path_err = std::max(cvode_path_err,
                              (coarse_path.trajectories[i].recorded - reference_path.trajectories[i].recorded).cwiseAbs().maxCoeff());
  auto rk4_path_err = [&](int blocks) {
    double e = 0.0;
    bool ev;
    Eigen::MatrixXd rec(4, R);
    for (int i = 0; i < M; ++i) {
      rk4(K, X0.col(i), blocks * R, &ev, blocks, &rec);
      e = std::max(e, (rec - reference_path.trajectories[i].recorded).cwiseAbs().maxCoeff());
    }
    return e;
  };
  int blocks = 1;
  while (rk4_path_err(blocks) > cvode_path_err && blocks < 100000) ++blocks;
  const int rk4_path_steps = blocks * R;

  std::printf("4-state cart-pole + saturated LQR, T = %.0f s, N = %d trajectories, best of %d, one event (root finding)\n",
              kHorizon, N, repeats);
  std::printf("CVODE Adams+fixed point rtol 1e-6 atol 1e-9: max endpoint error %.3g (vs rtol 1e-12 reference, %d samples)\n",
              cvode_err, M);
  std::printf("RK4 at matched accuracy: %d steps (h = %.4g s), max endpoint error %.3g\n", rk4_steps,
              kHorizon / rk4_steps, rk4_err(rk4_steps));
  std::printf("Along the path (max abs error over 100 times): CVODE %.3g; RK4 matched with %d steps (h = %.4g s): %.3g\n",
              cvode_path_err, rk4_path_steps, kHorizon / rk4_path_steps, rk4_path_err(rk4_path_steps / R));
  std::printf("%-44s %8s %12s %12s %14s\n", "variant", "threads", "wall s", "traj/s", "CPU us/traj");

  auto report = [&](const char* name, int threads, const Timing& t) {
    std::printf("%-44s %8d %12.3f %12.0f %14.1f\n", name, threads, t.wall, N / t.wall, 1e6 * t.cpu / N);
  };
  long steps_total = 0;
  for (int threads : {1, 2}) {
    EnsembleOptions o = eo;
    o.threads = threads;
    report("CVODE Adams+FP, C++ RHS", threads, best_of(repeats, [&] {
             const EnsembleResult r = integrate_ensemble(*loop, X0, events, o);
             steps_total = r.total_steps;
           }));
  }
  for (int threads : {1, 2}) {
    EnsembleOptions o = eo;
    o.threads = threads;
    report("CVODE Adams+FP, expression tape RHS", threads,
           best_of(repeats, [&] { integrate_ensemble(*expr_loop, X0, events, o); }));
  }
  for (int threads : {1, 2}) {
    EnsembleOptions o = eo;
    o.threads = threads;
    o.integrator.method = IntegratorMethod::kBdfDense;
    report("CVODE BDF+dense, C++ RHS (DQ Jacobian)", threads,
           best_of(repeats, [&] { integrate_ensemble(*loop, X0, events, o); }));
  }
  for (int threads : {1, 2}) {
    report("RK4 fixed step, C++ RHS", threads, best_of(repeats, [&] {
             std::vector<char> ev(static_cast<std::size_t>(N));
             parallel_for(static_cast<std::size_t>(N), threads, {}, [&](int, std::size_t i) {
               bool e;
               rk4(K, X0.col(static_cast<Eigen::Index>(i)), rk4_steps, &e);
               ev[i] = e;
             });
           }));
  }
  for (int threads : {1, 2}) {
    report("RK4 fixed step, path-matched accuracy", threads, best_of(repeats, [&] {
             parallel_for(static_cast<std::size_t>(N), threads, {}, [&](int, std::size_t i) {
               bool e;
               rk4(K, X0.col(static_cast<Eigen::Index>(i)), rk4_path_steps, &e);
             });
           }));
  }
  std::printf("CVODE internal steps per trajectory (Adams): %.1f\n", double(steps_total) / N);
  return 0;
}
