// Plant micro-benchmark: the cost of the plant operations a 1 kHz control tick uses, on the Gen3 arm alone and on
// the balance scene (Gen3 + cart-pole, 8 coordinates), with Debian's Simbody (internal asserts on, PITFALLS.md).
// Each operation is timed after changing the state, so cached realizations are not reused across iterations.

#include <benchmark/benchmark.h>

#include "models/plant.h"

namespace {

using mcv::models::ArmType;
using mcv::models::Plant;
using mcv::models::PlantSpec;

PlantSpec scene(bool cart_pole, bool rk3 = false) {
  PlantSpec spec;
  if (rk3) spec.options.integrator = mcv::models::PlantOptions::Integrator::kRungeKutta3;
  spec.arm = ArmType::kKinovaGen3;
  if (cart_pole) spec.scene.add(mcv::models::CartPoleSpec());
  return spec;
}

// Alternates between two nearby states so that every call re-realizes from Stage::Position.
struct Jiggle {
  explicit Jiggle(Plant& p) : plant(p), q0(p.q()), qd(Eigen::VectorXd::Constant(p.nq(), 0.1)) {}
  void next() {
    flip = !flip;
    plant.set_q(q0 + (flip ? 1e-3 : -1e-3) * Eigen::VectorXd::Ones(q0.size()));
    plant.set_qdot(qd);
  }
  Plant& plant;
  Eigen::VectorXd q0, qd;
  bool flip = false;
};

void BM_SetState(benchmark::State& st) {
  Plant plant(scene(st.range(0)));
  Jiggle j(plant);
  for (auto _ : st) j.next();
}

void BM_ForwardDynamics(benchmark::State& st) {
  Plant plant(scene(st.range(0)));
  Jiggle j(plant);
  const Eigen::VectorXd tau = plant.gravity_forces().head(7);
  for (auto _ : st) {
    j.next();
    benchmark::DoNotOptimize(plant.forward_dynamics(tau));
  }
}

void BM_MassMatrix(benchmark::State& st) {
  Plant plant(scene(st.range(0)));
  Jiggle j(plant);
  for (auto _ : st) {
    j.next();
    benchmark::DoNotOptimize(plant.mass_matrix());
  }
}

void BM_BiasForces(benchmark::State& st) {
  Plant plant(scene(st.range(0)));
  Jiggle j(plant);
  for (auto _ : st) {
    j.next();
    benchmark::DoNotOptimize(plant.bias_forces());
  }
}

void BM_EeJacobian(benchmark::State& st) {
  Plant plant(scene(st.range(0)));
  Jiggle j(plant);
  for (auto _ : st) {
    j.next();
    benchmark::DoNotOptimize(plant.ee_jacobian());
  }
}

void BM_Measurements(benchmark::State& st) {
  Plant plant(scene(st.range(0)));
  Jiggle j(plant);
  for (auto _ : st) {
    j.next();
    benchmark::DoNotOptimize(plant.measurements());
  }
}

// M, bias, gravity, J, pose, twist and Jdot qdot of the end effector from one realization (what the arm
// controllers read), into a reused DynamicsTerms.
void BM_EvaluateDynamics(benchmark::State& st) {
  Plant plant(scene(st.range(0)));
  Jiggle j(plant);
  mcv::models::DynamicsTerms terms;
  for (auto _ : st) {
    j.next();
    plant.evaluate_dynamics(terms);
    benchmark::DoNotOptimize(terms.M.data());
  }
}

// The measurement bundle refilled in place (the executor's per-tick read).
void BM_MeasurementsReused(benchmark::State& st) {
  Plant plant(scene(st.range(0)));
  Jiggle j(plant);
  mcv::models::Measurements y;
  for (auto _ : st) {
    j.next();
    plant.measurements(y);
    benchmark::DoNotOptimize(y.ee_pose.data());
  }
}

// Ticks run in episodes of 0.5 s from the home pose (PolePin = 0, at rest), so the state stays near the balance
// scene's operating point (a pole left to fall for seconds would measure a different, stiffer regime).
constexpr int kTicksPerEpisode = 500;
void restart(Plant& plant, const Eigen::VectorXd& q0, int& k) {
  plant.set_q(q0);
  plant.set_qdot(Eigen::VectorXd::Zero(q0.size()));
  plant.set_time(0.0);
  k = 0;
}

// One 1 ms zero-order-hold interval with gravity-compensating torques: the plant's share of a control tick.
void BM_AdvanceOneTick(benchmark::State& st) {
  Plant plant(scene(st.range(0), st.range(1)));
  const Eigen::VectorXd q0 = plant.q();
  const Eigen::VectorXd tau = plant.gravity_forces().head(7);
  int k = 0;
  for (auto _ : st) {
    if (k == kTicksPerEpisode) restart(plant, q0, k);
    plant.advance(tau, ++k * 1e-3);
  }
  st.counters["sim_s_per_s"] = benchmark::Counter(1e-3, benchmark::Counter::kIsIterationInvariantRate);
}

// The plant side of a typical tick: advance, then the quantities a pose/force controller reads.
void BM_TickPlantSide(benchmark::State& st) {
  Plant plant(scene(st.range(0), st.range(1)));
  const Eigen::VectorXd q0 = plant.q();
  Eigen::VectorXd tau = plant.gravity_forces().head(7);
  int k = 0;
  for (auto _ : st) {
    if (k == kTicksPerEpisode) restart(plant, q0, k);
    plant.advance(tau, ++k * 1e-3);
    const Eigen::MatrixXd M = plant.mass_matrix();
    const Eigen::MatrixXd J = plant.ee_jacobian();
    tau = plant.bias_forces().head(7);
    benchmark::DoNotOptimize(plant.measurements());
    benchmark::DoNotOptimize(M.data());
    benchmark::DoNotOptimize(J.data());
  }
  st.counters["sim_s_per_s"] = benchmark::Counter(1e-3, benchmark::Counter::kIsIterationInvariantRate);
}

// One 1 ms tick of the door scene on its plant options (tasks/open_door.yaml through TaskSpec::plant_spec():
// RungeKutta3 at 1e-4, steps of at most 1 ms). Argument 0: the door held shut (gravity compensation only: the
// latch and the regularised stiction hold it, the stiff case); 1: pulled open by 60 N along its arc (sliding).
// Episodes of 1 s from the closed door.
void BM_DoorTick(benchmark::State& st) {
  PlantSpec spec;
  mcv::models::DoorSpec door;
  door.radius = 0.5;
  spec.scene.add(door);
  spec.options.integrator = mcv::models::PlantOptions::Integrator::kRungeKutta3;
  spec.options.integrator_accuracy = 1e-4;
  spec.options.max_step = 1e-3;
  Plant plant(spec);
  const Eigen::VectorXd q0 = plant.q();
  const int hinge = plant.joint_index("DoorHinge");
  const double pull = st.range(0) == 1 ? 60.0 : 0.0;
  int k = 0;
  for (auto _ : st) {
    if (k == 1000) restart(plant, q0, k);
    const double q = plant.q()[hinge];
    const Eigen::Vector3d tangent(-std::cos(q), -std::sin(q), 0.0);
    const Eigen::VectorXd tau =
        plant.gravity_forces().head(7) + plant.ee_jacobian().leftCols(7).bottomRows(3).transpose() * (pull * tangent);
    plant.advance(tau, ++k * 1e-3);
  }
  st.counters["sim_s_per_s"] = benchmark::Counter(1e-3, benchmark::Counter::kIsIterationInvariantRate);
}

// Argument: 0 = Gen3 alone (7 coordinates), 1 = balance scene (Gen3 + cart + pole, 8 coordinates).
BENCHMARK(BM_SetState)->Arg(0)->Arg(1);
BENCHMARK(BM_ForwardDynamics)->Arg(0)->Arg(1);
BENCHMARK(BM_MassMatrix)->Arg(0)->Arg(1);
BENCHMARK(BM_BiasForces)->Arg(0)->Arg(1);
BENCHMARK(BM_EeJacobian)->Arg(0)->Arg(1);
BENCHMARK(BM_Measurements)->Arg(0)->Arg(1);
BENCHMARK(BM_EvaluateDynamics)->Arg(0)->Arg(1);
BENCHMARK(BM_MeasurementsReused)->Arg(0)->Arg(1);
// Second argument: 0 = RungeKuttaMerson (default), 1 = RungeKutta3; both at accuracy 1e-8.
BENCHMARK(BM_DoorTick)->Arg(0)->Arg(1);
BENCHMARK(BM_AdvanceOneTick)->Args({0, 0})->Args({1, 0})->Args({0, 1})->Args({1, 1});
BENCHMARK(BM_TickPlantSide)->Args({1, 0})->Args({1, 1});

}  // namespace

BENCHMARK_MAIN();
