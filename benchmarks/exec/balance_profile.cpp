// Balance-scene driver for profiling and integrator accuracy (benchmarks/RESULTS.md, "Executor").
//   balance_profile run INTEGRATOR [DURATION [CSV]]  one run; prints CPU/wall time, real-time factor, success;
//                                               writes the trajectory to CSV when given
//   balance_profile accuracy [DURATION]         every integrator against the RungeKuttaMerson 1e-8 reference
// INTEGRATOR: merson | rk3 | feldberg | semi_euler2 | verlet | merson_1e-6 | rk3_fixed | merson_fixed | heun_fixed |
//   kutta3_fixed | task (the task's own plant options, TaskSpec::plant_spec(); the variants() table below)
// Run under `valgrind --tool=callgrind` with a short DURATION (e.g. 0.5) for instruction counts.

#include <sys/resource.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "exec/executor.h"
#include "exec/reference_designs.h"
#include "exec/success.h"
#include "exec/task_spec.h"

namespace {

using mcv::models::PlantOptions;

double cpu_seconds() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
         1e-6 * static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

struct Variant {
  const char* name;
  PlantOptions::Integrator integrator;
  double accuracy;
  double fixed_step;  // 0: error-controlled
  bool task_default = false;  // true: the options of TaskSpec::plant_spec() as they are
};

const std::vector<Variant>& variants() {
  static const std::vector<Variant> v = {
      {"merson", PlantOptions::Integrator::kRungeKuttaMerson, 1e-8, 0.0},
      {"merson_1e-6", PlantOptions::Integrator::kRungeKuttaMerson, 1e-6, 0.0},
      {"merson_fixed", PlantOptions::Integrator::kRungeKuttaMerson, 1e-8, 1e-3},
      {"rk3", PlantOptions::Integrator::kRungeKutta3, 1e-8, 0.0},
      {"rk3_1e-6", PlantOptions::Integrator::kRungeKutta3, 1e-6, 0.0},
      {"rk3_fixed", PlantOptions::Integrator::kRungeKutta3, 1e-8, 1e-3},
      {"feldberg", PlantOptions::Integrator::kRungeKuttaFeldberg, 1e-8, 0.0},
      {"semi_euler2", PlantOptions::Integrator::kSemiExplicitEuler2, 1e-8, 0.0},
      {"semi_euler2_fixed", PlantOptions::Integrator::kSemiExplicitEuler2, 1e-8, 1e-3},
      {"verlet", PlantOptions::Integrator::kVerlet, 1e-8, 0.0},
      {"verlet_fixed", PlantOptions::Integrator::kVerlet, 1e-8, 1e-3},
      {"heun_fixed", PlantOptions::Integrator::kExplicitHeun, 1e-8, 1e-3},
      {"kutta3_fixed", PlantOptions::Integrator::kExplicitKutta3, 1e-8, 1e-3},
      {"task", PlantOptions::Integrator::kRungeKuttaMerson, 0.0, 0.0, true},
  };
  return v;
}

const Variant* find_variant(const std::string& name) {
  for (const Variant& v : variants())
    if (name == v.name) return &v;
  return nullptr;
}

struct Outcome {
  mcv::exec::RunResult result;
  double cpu = 0.0, wall = 0.0;
  bool success = false;
  mcv::models::IntegratorStatistics stats;
};

Outcome run_once(const Variant& v, double duration) {
  const mcv::exec::TaskSpec task = mcv::exec::load_task_spec("tasks/balance.yaml");
  const mcv::exec::BalanceDesign design = mcv::exec::make_balance_design(task);
  mcv::models::PlantSpec spec = task.plant_spec();
  if (!v.task_default) {
    spec.options.integrator = v.integrator;
    spec.options.integrator_accuracy = v.accuracy;
    spec.options.fixed_step = v.fixed_step;
  }
  mcv::models::Plant plant(spec);
  task.apply_initial_state(plant);
  mcv::exec::RunOptions options;
  options.duration = duration;
  options.control_period = task.control_period();
  Outcome o;
  const double c0 = cpu_seconds();
  const auto w0 = std::chrono::steady_clock::now();
  o.result = mcv::exec::run(design.system, plant, options);
  o.wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - w0).count();
  o.cpu = cpu_seconds() - c0;
  o.stats = plant.integrator_statistics();
  mcv::exec::BalanceCriterion criterion = task.balance;
  if (duration < criterion.settle_time) criterion.settle_time = duration;
  o.success = o.result.status == mcv::exec::RunStatus::kCompleted &&
              mcv::exec::evaluate_balance(o.result.trajectory, criterion).status ==
                  mcv::exec::SuccessStatus::kSucceeded;
  return o;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s run INTEGRATOR [DURATION] | accuracy [DURATION]\n", argv[0]);
    return 2;
  }
  const std::string mode = argv[1];
  if (mode == "run") {
    const Variant* v = argc > 2 ? find_variant(argv[2]) : nullptr;
    if (v == nullptr) {
      std::fprintf(stderr, "unknown integrator\n");
      return 2;
    }
    const double duration = argc > 3 ? std::atof(argv[3]) : 10.0;
    const Outcome o = run_once(*v, duration);
    if (argc > 4) o.result.trajectory.write_csv(argv[4]);  // e.g. to compare two builds' trajectories
    const double ticks = static_cast<double>(o.result.trajectory.samples.size());
    std::printf("%s: %.2f s simulated, CPU %.3f s (RTF %.1fx), wall %.3f s (RTF %.1fx), status %s, success %s, "
                "per tick: %.2f steps, %.2f attempts, %.2f realizations\n",
                v->name, o.result.end_time, o.cpu, duration / o.cpu, o.wall, duration / o.wall,
                mcv::exec::to_string(o.result.status), o.success ? "yes" : "no", o.stats.steps_taken / ticks,
                o.stats.steps_attempted / ticks, o.stats.realizations / ticks);
    return 0;
  }
  if (mode == "accuracy") {
    const double duration = argc > 2 ? std::atof(argv[2]) : 10.0;
    const Outcome ref = run_once(variants().front(), duration);
    const int pole = 7;
    std::printf("%-18s %8s %6s %8s %9s %14s %14s %14s\n", "integrator", "CPU s", "RTF", "success", "real/tick",
                "max|dpole| rad", "max|dq_arm| rad", "max|dee_pos| m");
    for (const Variant& v : variants()) {
      const Outcome o = run_once(v, duration);
      double dpole = 0.0, dq = 0.0, dee = 0.0;
      const auto& a = ref.result.trajectory.samples;
      const auto& b = o.result.trajectory.samples;
      const std::size_t n = std::min(a.size(), b.size());
      for (std::size_t k = 0; k < n; ++k) {
        dpole = std::max(dpole, std::abs(a[k].q[pole] - b[k].q[pole]));
        dq = std::max(dq, (a[k].q.head(7) - b[k].q.head(7)).cwiseAbs().maxCoeff());
        dee = std::max(dee, (a[k].ee_pose.tail(3) - b[k].ee_pose.tail(3)).cwiseAbs().maxCoeff());
      }
      if (a.size() != b.size()) dpole = dq = dee = INFINITY;
      std::printf("%-18s %8.3f %6.1f %8s %9.2f %14.2e %14.2e %14.2e\n", v.name, o.cpu, duration / o.cpu,
                  o.success ? "yes" : "no", o.stats.realizations / static_cast<double>(b.size()), dpole, dq, dee);
    }
    return 0;
  }
  std::fprintf(stderr, "unknown mode %s\n", mode.c_str());
  return 2;
}
