// The open-door runs on one core (benchmarks/RESULTS.md): a design file (the synthesized design.py) compiled and
// run on the task's plant for the task's duration, and the position-controlled baseline
// (exec::make_door_position_baseline), each with its CPU time (getrusage), real-time factor (simulated / CPU) and
// the open_door checks: peak grasp force, peak torque ratio, door angle.
//   door_run TASK DESIGN.py    e.g. bin/door_run tasks/open_door.yaml /tmp/out/design.py (from the source root)

#include <sys/resource.h>

#include <cstdio>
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

void report(const char* what, const mcv::exec::ControlSystem& system, const mcv::exec::TaskSpec& task) {
  const double t0 = cpu_seconds();
  const mcv::exec::RunResult run = mcv::exec::run_task(system, task);
  const double cpu = cpu_seconds() - t0;
  const mcv::exec::SuccessReport success = mcv::exec::evaluate_task(run, task);
  std::printf("%s: %g s simulated in %.3f s CPU, real-time factor %.2f\n%s", what, task.duration, cpu,
              task.duration / cpu, success.summary().c_str());
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: door_run TASK DESIGN.py\n");
    return 2;
  }
  try {
    const mcv::exec::TaskSpec task = mcv::exec::load_task_spec(argv[1]);
    const mcv::synth::Design design = mcv::synth::Design::from_canonical_text(mcv::read_text_file(argv[2]), argv[2]);
    const mcv::synth::CompiledDesign compiled = mcv::synth::compile_design(design, mcv::synth::make_compile_context(task));
    report("design", *compiled.system, task);
    report("position-controlled baseline (arc planned for r = 0.4 m)", mcv::exec::make_door_position_baseline(task),
           task);
  } catch (const mcv::Error& e) {
    std::fprintf(stderr, "door_run: %s\n", e.what());
    return 2;
  }
  return 0;
}
