// Balance certification benchmark (issue 4): the hand-designed Gen3 balance loop (exec/reference_designs.h) on the
// real Simbody plant, as verify closed loops (exec/plant_closed_loop.h).
//   1. plant_stability: time to linearize at the equilibrium and certify semistability (verify::
//      check_plant_semistability: the arm's self-motion is a manifold of equilibria; sampled-data ZOH formula from the
//      continuous linearization; central differences of the executor's one-period map).
//   2. Throughput of sampled nonlinear trajectories (verify::integrate_ensemble) over a horizon from initial pole
//      angles uniform in [-0.1, 0.1] rad (fixed seed), with 1 and 2 threads, for the discrete loop (the
//      executor's map: Simbody RungeKuttaMerson at 1e-8 per tick) and the sampled-data loop (CVODE Adams,
//      re-initialised at every tick). Reports wall and process CPU time (the machine is shared) and checks that
//      the final states do not depend on the thread count.
// Usage: bench_certify_balance [samples=20] [horizon_s=2]

#include <sys/resource.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <random>
#include <string>

#include "exec/plant_closed_loop.h"
#include "exec/reference_designs.h"
#include "verify/semistability.h"
#include "exec/task_spec.h"
#include "verify/ensemble.h"
#include "verify/obligations.h"

namespace {

using namespace mcv;

double cpu_seconds() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
         1e-6 * static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

struct Timer {
  std::chrono::steady_clock::time_point w0 = std::chrono::steady_clock::now();
  double c0 = cpu_seconds();
  double wall() const { return std::chrono::duration<double>(std::chrono::steady_clock::now() - w0).count(); }
  double cpu() const { return cpu_seconds() - c0; }
};

}  // namespace

int main(int argc, char** argv) {
  const int samples = argc > 1 ? std::atoi(argv[1]) : 20;
  const double horizon = argc > 2 ? std::atof(argv[2]) : 2.0;
  if (samples < 1 || !(horizon > 0.0)) {
    std::fprintf(stderr, "usage: bench_certify_balance [samples >= 1] [horizon_s > 0]\n");
    return 2;
  }
  const exec::TaskSpec task = exec::load_task_spec("tasks/balance.yaml");
  const models::PlantSpec spec = task.plant_spec();
  exec::BalanceDesign design = exec::make_balance_design(task);
  const auto system = std::make_shared<const exec::ControlSystem>(std::move(design.system));

  exec::PlantLoopOptions sd;
  sd.control_period = task.control_period();
  exec::PlantLoopOptions dt = sd;
  dt.time_model = verify::TimeModel::kDiscrete;
  const auto sampled = exec::make_plant_closed_loop(system, spec, sd);
  const auto discrete = exec::make_plant_closed_loop(system, spec, dt);
  const int n = sampled->state_dimension();
  const int nq = n / 2;
  Eigen::VectorXd q_eq = Eigen::VectorXd::Zero(nq);
  q_eq.head(7) = models::home_configuration(spec.arm);
  const Eigen::VectorXd x_eq = exec::plant_loop_state(q_eq);

  std::printf("Gen3 balance loop: n = %d, T = %g s\n\n", n, sd.control_period);
  std::printf("| plant_stability (semistability) | status | transversal spectral radius | strict radius | residual | "
              "wall s | CPU s |\n|---|---|---|---|---|---|---|\n");
  for (const auto* loop : {sampled.get(), discrete.get()}) {
    constexpr int kRepeats = 5;
    double best_wall = INFINITY, best_cpu = INFINITY;
    verify::Obligation ob;
    for (int r = 0; r < kRepeats; ++r) {
      const Timer t;
      ob = verify::check_plant_semistability(*loop, x_eq);
      best_wall = std::min(best_wall, t.wall());
      best_cpu = std::min(best_cpu, t.cpu());
    }
    std::printf("| %s | %s | %.9f | %.9f | %.2e | %.4f | %.4f |\n",
                loop->time_model() == verify::TimeModel::kSampledData ? "sampled-data (ZOH formula)"
                                                                       : "discrete (one-period map)",
                verify::to_string(ob.status), ob.evidence.value("transversal_spectral_radius", NAN),
                ob.evidence.at("sampled_data").at("spectral_radius").get<double>(),
                ob.evidence.at("equilibrium_residual").get<double>(), best_wall, best_cpu);
  }

  // Initial states: the equilibrium with PolePin uniform in [-0.1, 0.1] rad (fixed seed).
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> angle(-0.1, 0.1);
  Eigen::MatrixXd X0(n, samples);
  for (int i = 0; i < samples; ++i) {
    X0.col(i) = x_eq;
    X0(nq - 1, i) = angle(rng);
  }
  std::printf("\n%d trajectories of %g s (%ld ticks each), PolePin(0) ~ U[-0.1, 0.1]\n\n", samples, horizon,
              std::lround(horizon / sd.control_period));
  std::printf("| loop | threads | wall s | CPU s | trajectories/s (wall) | CPU s per trajectory | completed | "
              "max abs PolePin(T) |\n|---|---|---|---|---|---|---|---|\n");
  Eigen::MatrixXd end_discrete;
  for (const auto* loop : {discrete.get(), sampled.get()}) {
    Eigen::MatrixXd first;
    for (int threads : {1, 2}) {
      verify::EnsembleOptions o;
      o.horizon = horizon;
      o.threads = threads;
      o.integrator.method = verify::IntegratorMethod::kAdams;
      o.integrator.rtol = 1e-8;
      o.integrator.atol = 1e-10;
      const Timer t;
      const verify::EnsembleResult r = verify::integrate_ensemble(*loop, X0, {}, o);
      const double wall = t.wall(), cpu = t.cpu();
      Eigen::MatrixXd ends(n, samples);
      double max_pole = 0.0;
      for (int i = 0; i < samples; ++i) {
        ends.col(i) = r.trajectories[static_cast<std::size_t>(i)].x_end;
        max_pole = std::max(max_pole, std::abs(ends(nq - 1, i)));
      }
      if (threads == 1) first = ends;
      const bool same = threads == 1 || (ends.array() == first.array()).all();
      std::printf("| %s | %d | %.3f | %.3f | %.2f | %.4f | %zu/%d | %.3g |%s\n",
                  loop->time_model() == verify::TimeModel::kDiscrete ? "discrete (Simbody RKM 1e-8)"
                                                                     : "sampled-data (CVODE Adams 1e-8)",
                  r.threads, wall, cpu, samples / wall, cpu / samples, r.completed, samples, max_pole,
                  same ? "" : " RESULTS DIFFER FROM 1 THREAD");
    }
    if (loop == discrete.get()) {
      end_discrete = first;
    } else {
      std::printf("\nmax |x_end(discrete) - x_end(sampled-data)| over all samples and coordinates: %.3g\n",
                  (end_discrete - first).cwiseAbs().maxCoeff());
    }
  }
  return 0;
}
