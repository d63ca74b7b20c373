// The wiping design (tests/synth/data/wipe_design.py, as the builtin designer writes it; issue 11): CartesianInterpolationController across the strip
// and PoseForceController holding the desired wrench [0, 0, 0, 0, 0, -5] along the board's normal. It is certified
// on tasks/wipe.yaml (every obligation the templates and the task bring) and its run meets the criterion; on the
// board 1 cm off its nominal height it still does, while the position-controlled baseline of the same path
// (exec::make_wipe_position_baseline) misses the lowered board or presses far harder on the raised one.

#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <iostream>

#include "core/io.h"
#include "exec/reference_designs.h"
#include "exec/task_run.h"
#include "exec/task_spec.h"
#include "synth/builtin_designer.h"
#include "synth/certify.h"
#include "synth/design.h"
#include "synth/design_compiler.h"
#include "synth/synthesize.h"
#include "verify/certificate.h"

namespace mcv::synth {
namespace {

constexpr const char* kTask = "tasks/wipe.yaml";
constexpr const char* kDesign = "tests/synth/data/wipe_design.py";

// The task with the board's top `offset` metres off its nominal 0.1 m (the arm starts on the true board).
exec::TaskSpec task_with_board_offset(double offset) {
  std::string text = read_text_file(kTask);
  const std::string key = "    board_height: 0.1 ";
  const std::size_t at = text.find(key);
  EXPECT_NE(at, std::string::npos);
  text.replace(at, key.size(), "    board_height: " + std::to_string(0.1 + offset) + " ");
  const auto dir = std::filesystem::temp_directory_path() / "mcv_wipe_design_test";
  std::filesystem::create_directories(dir);
  const std::string path = (dir / ("wipe_" + std::to_string(offset) + ".yaml")).string();
  write_file_atomic(path, text);
  return exec::load_task_spec(path);
}

struct Compiled {
  CompileContext ctx;
  CompiledDesign design;
  exec::DesignUnderTest under_test;
};

Compiled compiled_for(const exec::TaskSpec& task) {
  const std::string text = verify::canonical_text(read_text_file(kDesign));
  CompileContext ctx = make_compile_context(task);
  CompiledDesign d = compile_design(Design::from_canonical_text(text, "design"), ctx);
  exec::DesignUnderTest u = design_under_test(d, ctx);
  return {std::move(ctx), std::move(d), std::move(u)};
}

struct Figures {
  exec::SuccessReport report;
  exec::WipeMeasures measures;
  double peak_torque_ratio = 0.0;  // max |tau_i| / effort_i
  double cpu_seconds = 0.0;
};

Figures run_and_measure(const exec::ControlSystem& system, const exec::TaskSpec& task) {
  const auto t0 = std::chrono::steady_clock::now();
  const exec::RunResult run = exec::run_task(system, task);
  Figures f;
  f.cpu_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  f.report = exec::evaluate_task(run, task);
  f.measures = exec::measure_wipe(run.trajectory, task.wipe, task.plant_spec());
  const Eigen::VectorXd effort = models::Plant(task.plant_spec()).effort_limits();
  for (const exec::TrajectorySample& s : run.trajectory.samples)
    f.peak_torque_ratio = std::max(f.peak_torque_ratio, s.tau.cwiseAbs().cwiseQuotient(effort).maxCoeff());
  return f;
}

void print(const std::string& what, const Figures& f) {
  std::cout << what << ": erased " << f.measures.erased_fraction << ", force in band over " << f.measures.band_fraction
            << " of " << f.measures.path_length << " m, peak " << f.measures.peak_force << " N, mean "
            << f.measures.mean_force << " N, tip from y = " << f.measures.tip.front().y() << " to "
            << f.measures.tip.back().y() << " m, peak |tau|/effort " << f.peak_torque_ratio << ", run " << f.cpu_seconds
            << " s wall for " << f.measures.time.size() << " ticks\n"
            << f.report.summary();
}

TEST(WipeDesign, IsCertifiedAndItsRunWipesTheStrip) {
  const exec::TaskSpec task = exec::load_task_spec(kTask);
  const Compiled c = compiled_for(task);
  CertifyOptions o;
  o.threads = 2;
  const auto t0 = std::chrono::steady_clock::now();
  const CertificationOutcome out = certify_design(c.design, task, c.ctx, o);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::cout << "certification " << seconds << " s wall on 2 threads\n";
  for (const verify::Obligation& ob : out.obligations) {
    std::cout << "  " << ob.name << ": " << verify::to_string(ob.status) << " (" << ob.seconds << " s) " << ob.message
              << "\n";
    EXPECT_EQ(ob.status, verify::ObligationStatus::kCertified) << ob.name << ": " << ob.message;
  }
  bool limits = false, stability = false;
  for (const verify::Obligation& ob : out.obligations) {
    limits = limits || ob.name == "actuator_limits";
    stability = stability || ob.name == "plant_stability";
  }
  EXPECT_TRUE(limits);
  EXPECT_TRUE(stability);
  // The interaction loop's equilibrium presses the board: the tip F / k = 0.5 mm deep.
  ASSERT_EQ(out.x_eq.size(), 14);
  models::Plant plant(task.plant_spec());
  plant.set_state(out.x_eq.head(7), out.x_eq.tail(7));
  EXPECT_NEAR(plant.wrench("Contact")[5], 5.0, 0.05);

  const Figures f = run_and_measure(*c.under_test.system, task);
  print("force-controlled design", f);
  EXPECT_EQ(f.report.status, exec::SuccessStatus::kSucceeded) << f.report.summary();
  EXPECT_GE(f.measures.erased_fraction, 0.95);
  EXPECT_GE(f.measures.band_fraction, 0.9);
  EXPECT_LE(f.measures.peak_force, 30.0);
}

// Issue 11's baseline: the same path under pure position control with the board 1 cm off its nominal height,
// beside the force-controlled design on the same boards.
TEST(WipeDesign, PositionControlOfTheSamePathFailsWhenTheBoardIsOneCentimetreOff) {
  for (const double offset : {-0.01, 0.01}) {
    const exec::TaskSpec task = task_with_board_offset(offset);
    const Compiled c = compiled_for(task);
    const Figures force = run_and_measure(*c.under_test.system, task);
    exec::WipeBaselineOptions bo;
    bo.planned_height = 0.1;  // the nominal board
    const Figures position = run_and_measure(exec::make_wipe_position_baseline(task, bo), task);
    const std::string board = "board " + std::to_string(offset * 100) + " cm off";
    print("force-controlled design, " + board, force);
    print("position-controlled baseline, " + board, position);
    EXPECT_EQ(force.report.status, exec::SuccessStatus::kSucceeded) << force.report.summary();
    EXPECT_EQ(position.report.status, exec::SuccessStatus::kFailed) << position.report.summary();
    if (offset < 0) {
      // The plan hovers 1 cm above the lowered board: far less erased.
      EXPECT_LT(position.measures.erased_fraction, 0.5 * force.measures.erased_fraction);
    } else {
      // The plan pushes 1 cm into the raised board: far harder than the force design.
      EXPECT_GT(position.measures.peak_force, 3.0 * force.measures.peak_force);
      EXPECT_GT(position.measures.peak_force, 30.0);
    }
  }
}


// The builtin designer writes this design from the conversation alone (`mcverify synthesize --task tasks/wipe.yaml
// --certify` certifies and runs it, exit 0): the board, the marks and the criterion reach it in the opening.
TEST(WipeDesign, TheBuiltinDesignerWritesItFromTheOpening) {
  const exec::TaskSpec task = exec::load_task_spec(kTask);
  const std::string words = task_in_words(task, make_compile_context(task));
  for (const char* part : {"Scene: a wiping board, its top face at height 0.1 m",
                           "a strip of marks 0.02 m wide from (0.5, -0.2) to (0.5, 0.2)",
                           "Success criterion (wipe): the desired wrench [0, 0, 0, 0, 0, -5] N",
                           "within [2.5, 10] N over at least 0.9 of the wiping path"})
    EXPECT_NE(words.find(part), std::string::npos) << part << "\n" << words;
  BuiltinDesigner designer;
  SynthesisOptions o;
  o.certify = false;
  const SynthesisResult r = synthesize(task, read_text_file(kTask), designer, o);
  EXPECT_EQ(verify::canonical_text(r.design_text), verify::canonical_text(read_text_file(kDesign)));
}

}  // namespace
}  // namespace mcv::synth
