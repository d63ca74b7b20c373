// Executor benchmarks: the real-time factor of the balance scene (10 s at 1 kHz, hand-designed LQR + pose/force
// controller on the Gen3 + cart-pole plant) and the cost of one control tick. "Executor" in benchmarks/RESULTS.md.

#include <benchmark/benchmark.h>

#include "exec/executor.h"
#include "exec/reference_designs.h"
#include "exec/task_spec.h"

namespace {

using mcv::exec::BalanceDesign;
using mcv::exec::TaskSpec;

const TaskSpec& task() {
  static const TaskSpec t = mcv::exec::load_task_spec("tasks/balance.yaml");
  return t;
}

// Whole balance run; counter real_time_factor = simulated seconds / wall seconds.
void BM_BalanceRun(benchmark::State& state) {
  const BalanceDesign design = mcv::exec::make_balance_design(task());
  mcv::models::PlantSpec spec = task().plant_spec();
  // 0: RungeKuttaMerson at 1e-8 (error-controlled), 1: RungeKutta3 at 1e-8, 2: RungeKutta3 with a fixed 1 ms
  // step (one step per tick), 3: RungeKuttaMerson with a fixed 1 ms step, 4: our explicit Heun rule at a fixed
  // 1 ms step, 5: our explicit Kutta3 rule at a fixed 1 ms step.
  using I = mcv::models::PlantOptions::Integrator;
  const int variant = static_cast<int>(state.range(0));
  const I integrators[] = {I::kRungeKuttaMerson, I::kRungeKutta3,  I::kRungeKutta3,
                           I::kRungeKuttaMerson, I::kExplicitHeun, I::kExplicitKutta3};
  spec.options.integrator = integrators[variant];
  spec.options.fixed_step = variant >= 2 ? task().control_period() : 0.0;
  mcv::models::Plant plant(spec);
  mcv::exec::RunOptions options;
  options.duration = task().duration;
  options.control_period = task().control_period();
  for (auto _ : state) {
    task().apply_initial_state(plant);
    const mcv::exec::RunResult r = mcv::exec::run(design.system, plant, options);
    if (r.status != mcv::exec::RunStatus::kCompleted) state.SkipWithError(r.message.c_str());
    benchmark::DoNotOptimize(r.trajectory.samples.back().q);
  }
  state.counters["real_time_factor"] =
      benchmark::Counter(task().duration * static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  const char* labels[] = {"RungeKuttaMerson",         "RungeKutta3",         "RungeKutta3 fixed 1 ms",
                          "RungeKuttaMerson fixed 1 ms", "ExplicitHeun fixed 1 ms", "ExplicitKutta3 fixed 1 ms"};
  state.SetLabel(labels[variant]);
}
BENCHMARK(BM_BalanceRun)->DenseRange(0, 5)->Unit(benchmark::kMillisecond)->Iterations(3)->UseRealTime();

// One control tick, controller side: ControlSystem::step (task converter, LQR, tracking converter,
// PoseForceController with its model plant: M, J, bias, pose) at a mid-swing state.
void BM_ControlTick(benchmark::State& state) {
  const BalanceDesign design = mcv::exec::make_balance_design(task());
  mcv::models::Plant plant(task().plant_spec());
  task().apply_initial_state(plant);
  const mcv::models::Measurements y = plant.measurements();
  auto ws = design.system.make_workspace();
  const auto s0 = design.system.initial_state();
  for (auto _ : state) {
    const mcv::exec::ControlStep step = design.system.step(y, s0, ws);
    benchmark::DoNotOptimize(step.tau);
  }
}
BENCHMARK(BM_ControlTick)->Unit(benchmark::kMicrosecond);

// The plant's measurement bundle, read once per tick by the executor.
void BM_Measurements(benchmark::State& state) {
  mcv::models::Plant plant(task().plant_spec());
  task().apply_initial_state(plant);
  const Eigen::VectorXd q = plant.q();
  for (auto _ : state) {
    plant.set_q(q);  // invalidate the realization, as a tick does
    benchmark::DoNotOptimize(plant.measurements());
  }
}
BENCHMARK(BM_Measurements)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
