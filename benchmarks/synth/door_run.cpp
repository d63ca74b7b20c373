// The open-door runs on one core (benchmarks/RESULTS.md): a design file (the synthesized design.py) compiled and
// run on the task's plant for the task's duration, and the position-controlled baseline
// (exec::make_door_position_baseline), each with its CPU time (getrusage), real-time factor (simulated / CPU) and
// the open_door checks: peak grasp force, peak torque ratio, door angle, and each arm joint's peak velocity usage
// |qdot_i| / velocity limit_i (what actuator_limits checks) with its time.
//   door_run TASK DESIGN.py [PROFILE.csv]    e.g. bin/door_run tasks/open_door.yaml /tmp/out/design.py
// PROFILE.csv (optional): the design's run tick by tick: time, each joint's q and velocity usage, and the arm's
// Jacobian's singular values (end-effector frame, rotation first) at that configuration.

#include <sys/resource.h>

#include <cstdio>
#include <fstream>
#include <iostream>

#include "core/error.h"
#include "core/io.h"
#include "exec/reference_designs.h"
#include "exec/task_run.h"
#include "synth/design.h"
#include "synth/design_compiler.h"

namespace {

double cpu_seconds() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
         1e-6 * static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

// Each arm joint's peak |qdot_i| / velocity limit_i over the run, with its time.
void velocity_usage(const mcv::exec::Trajectory& tr, const std::vector<mcv::models::JointInfo>& joints) {
  std::printf("peak joint velocity usage (|qdot| / URDF velocity limit):");
  for (int i = 0; i < tr.n_arm; ++i) {
    double peak = 0.0, at = 0.0;
    for (const mcv::exec::TrajectorySample& s : tr.samples)
      if (std::abs(s.qdot[i]) / joints[static_cast<std::size_t>(i)].velocity_limit > peak)
        peak = std::abs(s.qdot[i]) / joints[static_cast<std::size_t>(i)].velocity_limit, at = s.time;
    std::printf(" %s %.3f (t = %.3f s)", joints[static_cast<std::size_t>(i)].name.c_str(), peak, at);
  }
  std::printf("\n");
}

int s_size(const mcv::exec::Trajectory& tr) {
  return tr.samples.empty() ? 0 : static_cast<int>(tr.samples.front().task_control.size());
}
int s_nq(const mcv::exec::Trajectory& tr) {
  return tr.samples.empty() ? 0 : static_cast<int>(tr.samples.front().q.size());
}

void write_profile(const mcv::exec::Trajectory& tr, const mcv::exec::TaskSpec& task, const std::string& path) {
  mcv::models::PlantSpec arm_only = task.plant_spec();
  arm_only.scene = {};
  mcv::models::Plant arm(arm_only);
  const auto& joints = arm.joints();
  std::ofstream out(path);
  out << "time";
  for (int i = 0; i < tr.n_arm; ++i) out << ",q_" << joints[i].name << ",usage_" << joints[i].name;
  for (int k = 0; k < 6; ++k) out << ",sigma_" << k;
  for (int k = 0; k < 6; ++k) out << ",ee_" << k;
  for (int k = 0; k < s_size(tr); ++k) out << ",task_control_" << k;
  for (int k = tr.n_arm; k < s_nq(tr); ++k) out << ",q_" << tr.joint_names[static_cast<std::size_t>(k)];
  out << "\n";
  for (const mcv::exec::TrajectorySample& s : tr.samples) {
    arm.set_q(s.q.head(tr.n_arm));
    const Eigen::JacobiSVD<Eigen::MatrixXd> svd(arm.ee_jacobian());
    out << s.time;
    for (int i = 0; i < tr.n_arm; ++i) out << "," << s.q[i] << "," << s.qdot[i] / joints[i].velocity_limit;
    for (int k = 0; k < 6; ++k) out << "," << svd.singularValues()[k];
    for (int k = 0; k < 6; ++k) out << "," << s.ee_pose[k];
    for (int k = 0; k < s_size(tr); ++k) out << "," << s.task_control[k];
    for (int k = tr.n_arm; k < s_nq(tr); ++k) out << "," << s.q[k];
    out << "\n";
  }
}

mcv::exec::RunResult report(const char* what, const mcv::exec::ControlSystem& system,
                            const mcv::exec::TaskSpec& task) {
  const double t0 = cpu_seconds();
  mcv::exec::RunResult run = mcv::exec::run_task(system, task);
  const double cpu = cpu_seconds() - t0;
  const mcv::exec::SuccessReport success = mcv::exec::evaluate_task(run, task);
  std::printf("%s: %g s simulated in %.3f s CPU, real-time factor %.2f\n%s", what, task.duration, cpu,
              task.duration / cpu, success.summary().c_str());
  velocity_usage(run.trajectory, mcv::models::Plant(task.plant_spec()).joints());
  return run;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3 && argc != 4) {
    std::fprintf(stderr, "usage: door_run TASK DESIGN.py [PROFILE.csv]\n");
    return 2;
  }
  try {
    const mcv::exec::TaskSpec task = mcv::exec::load_task_spec(argv[1]);
    const mcv::synth::Design design = mcv::synth::Design::from_canonical_text(mcv::read_text_file(argv[2]), argv[2]);
    const mcv::synth::CompiledDesign compiled = mcv::synth::compile_design(design, mcv::synth::make_compile_context(task));
    const mcv::exec::RunResult run = report("design", *compiled.system, task);
    if (argc == 4) write_profile(run.trajectory, task, argv[3]);
    report("position-controlled baseline (arc planned for r = 0.4 m)", mcv::exec::make_door_position_baseline(task),
           task);
  } catch (const mcv::Error& e) {
    std::fprintf(stderr, "door_run: %s\n", e.what());
    return 2;
  }
  return 0;
}
