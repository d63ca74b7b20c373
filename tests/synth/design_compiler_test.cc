// The design compiler (issue 5): design text -> lang -> templates -> exec::ControlSystem, on real Simbody.

#include <gtest/gtest.h>

#include <cstdio>
#include <string>
#include <thread>

#include "exec/executor.h"
#include "exec/reference_designs.h"
#include "exec/success.h"
#include "exec/task_spec.h"
#include "lang/lang_error.h"
#include "synth/design.h"
#include "synth/design_compiler.h"
#include "test_util.h"

namespace mcv::synth {
namespace {

// The language design and the C++ reference compute the same floating-point operations in the same order up to
// the Riccati solve and the converters; what remains is rounding: 1e-9 relative to the largest torque.
constexpr double kTorqueAgreement = 1e-9;

std::string format_full(double x) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.17g", x);
  return buf;
}

// The hand-designed balance (exec/reference_designs.cpp) written as design blocks, as the prompts ask for them.
Design balance_design(double effective_cart_mass) {
  Design d = Design::blank();
  d.replace_step("task_model",
                 "import numpy as np\n"
                 "M = " + format_full(effective_cart_mass) + "  # cart + arm inertia along y, kg\n"
                 "m = 0.01\n"
                 "l = 0.25\n"
                 "g = 9.81\n"
                 "A = np.array([[0, 0, 1, 0], [0, 0, 0, 1], [0, m * g / M, 0, 0], [0, (M + m) * g / (M * l), 0, 0]])\n"
                 "B = np.array([[0], [0], [1 / M], [1 / (M * l)]])\n"
                 "task_model = setup_linear_model(np.zeros(4), np.zeros(1), A, B)\n");
  d.replace_step("tracking_model", "tracking_model = setup_arm_with_objects_model(arm_type, object_info)\n");
  d.replace_step("task_controller",
                 "Q = np.diag([2000.0, 100.0, 10.0, 1.0])\n"
                 "R = np.array([[1.0]])\n"
                 "task_controller = LQRController(task_model, Q, R)\n");
  d.replace_step("tracking_controller",
                 "tracking_controller = PoseForceController(tracking_model, force_control_axis_mask=[0, 0, 0, 0, 1, 0])\n");
  d.replace_step("task_converter",
                 "def x(measured_ee_pose, measured_ee_twist, measured_joint_states, controller_parameters):\n"
                 "    y0 = controller_parameters[\"initial_ee_pose\"][4]\n"
                 "    pole = measured_joint_states[\"PolePin\"]\n"
                 "    return np.array([measured_ee_pose[4] - y0, pole[\"positions\"][0], measured_ee_twist[4],\n"
                 "                     pole[\"velocities\"][0]])\n");
  d.replace_step("tracking_converter",
                 "def target_pose(controller_parameters):\n"
                 "    return controller_parameters[\"initial_ee_pose\"]\n"
                 "\n"
                 "def wrench(task_u):\n"
                 "    w = np.zeros(6)\n"
                 "    w[4] = task_u[0]\n"
                 "    return w\n");
  return d;
}

class DesignCompiler : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    task_ = new exec::TaskSpec(exec::load_task_spec("tasks/balance.yaml"));
    context_ = new CompileContext(make_compile_context(*task_));
    reference_ = new exec::BalanceDesign(exec::make_balance_design(*task_));
  }
  static void TearDownTestSuite() {
    delete reference_;
    delete context_;
    delete task_;
  }
  static Design balance() { return balance_design(reference_->effective_cart_mass); }

  // The LangError message compile_design throws for `d` (fails the test when it compiles).
  static std::string error_of(const Design& d) {
    try {
      compile_design(d, *context_);
    } catch (const lang::LangError& e) {
      return e.what();
    }
    ADD_FAILURE() << "the design compiled";
    return "";
  }

  static exec::TaskSpec* task_;
  static CompileContext* context_;
  static exec::BalanceDesign* reference_;
};
exec::TaskSpec* DesignCompiler::task_ = nullptr;
CompileContext* DesignCompiler::context_ = nullptr;
exec::BalanceDesign* DesignCompiler::reference_ = nullptr;

TEST_F(DesignCompiler, BlankDesignOutputsZeroTorques) {
  const CompiledDesign c = compile_design(Design::blank(), *context_);
  EXPECT_EQ(c.system->task_controller(), nullptr);
  EXPECT_EQ(c.tracking_controller_template, "IdentityController");
  auto ws = c.system->make_workspace();
  const exec::ControlStep s = c.system->step(context_->sample, c.system->initial_state(), ws);
  ASSERT_EQ(s.tau.size(), 7);
  EXPECT_EQ(s.tau.cwiseAbs().maxCoeff(), 0.0);
}

TEST_F(DesignCompiler, BalanceTorquesAgreeWithReferenceDesign) {
  const CompiledDesign c = compile_design(balance(), *context_);
  EXPECT_EQ(c.task_controller_template, "LQRController");
  const auto& lqr = dynamic_cast<const controllers::LqrController&>(*c.system->task_controller());
  EXPECT_LT((lqr.K() - reference_->K).norm(), 1e-12 * reference_->K.norm());

  models::Plant plant(task_->plant_spec());
  task_->apply_initial_state(plant);
  auto ws = c.system->make_workspace();
  auto ref_ws = reference_->system.make_workspace();
  // The initial state and a perturbed one (pole, arm and velocities away from rest).
  for (int k = 0; k < 2; ++k) {
    if (k == 1) {
      Eigen::VectorXd q = plant.q(), qd = Eigen::VectorXd::Zero(plant.nq());
      q.head(7).array() += 0.05;
      q[7] = -0.2;
      qd.setLinSpaced(plant.nq(), -0.3, 0.4);
      plant.set_q(q);
      plant.set_qdot(qd);
    }
    const models::Measurements y = plant.measurements();
    const exec::ControlStep a = c.system->step(y, c.system->initial_state(), ws);
    const exec::ControlStep b = reference_->system.step(y, reference_->system.initial_state(), ref_ws);
    EXPECT_LE((a.tau - b.tau).cwiseAbs().maxCoeff(), kTorqueAgreement * b.tau.cwiseAbs().maxCoeff()) << k;
    EXPECT_LE((a.task_state - b.task_state).cwiseAbs().maxCoeff(), 1e-15) << k;
  }
}

TEST_F(DesignCompiler, BalanceDesignHoldsThePoleFor10Seconds) {
  const CompiledDesign c = compile_design(balance(), *context_);
  models::Plant plant(task_->plant_spec());
  task_->apply_initial_state(plant);
  exec::RunOptions options;
  options.control_period = task_->control_period();
  options.duration = task_->duration;
  const exec::RunResult r = exec::run(*c.system, plant, options);
  ASSERT_EQ(r.status, exec::RunStatus::kCompleted) << r.message;
  const exec::SuccessReport report = exec::evaluate_balance(r.trajectory, task_->balance);
  EXPECT_EQ(report.status, exec::SuccessStatus::kSucceeded) << report.summary();
}

TEST_F(DesignCompiler, ConvertersAreSafeToCallConcurrently) {
  const CompiledDesign c = compile_design(balance(), *context_);
  auto ws0 = c.system->make_workspace();
  const Eigen::VectorXd expected = c.system->step(context_->sample, c.system->initial_state(), ws0).tau;
  std::vector<double> worst(2, 0.0);
  std::vector<std::thread> threads;
  for (int t = 0; t < 2; ++t)
    threads.emplace_back([&, t] {
      auto ws = c.system->make_workspace();
      for (int i = 0; i < 200; ++i)
        worst[t] = std::max(worst[t],
                            (c.system->step(context_->sample, c.system->initial_state(), ws).tau - expected)
                                .cwiseAbs()
                                .maxCoeff());
    });
  for (auto& th : threads) th.join();
  EXPECT_EQ(worst[0], 0.0);
  EXPECT_EQ(worst[1], 0.0);
}

TEST_F(DesignCompiler, InventedTemplateArgumentIsRejected) {
  Design d = balance();
  d.replace_step("task_controller",
                 "Q = np.diag([2000.0, 100.0, 10.0, 1.0])\n"
                 "task_controller = LQRController(task_model, Q, np.eye(1), gain_scale=2.0)\n");
  EXPECT_EQ(error_of(d),
            "step \"task_controller\", line 2, column 19: expected a keyword argument of LQRController (model, Q, "
            "R, x0, u0, discrete_period), found \"gain_scale=\"");
}

TEST_F(DesignCompiler, StateNamesMustNameEveryComponent) {
  Design d = balance();
  std::string tm = d.text("task_model");
  const std::string call = "setup_linear_model(np.zeros(4), np.zeros(1), A, B)";
  const auto at = tm.find(call);
  ASSERT_NE(at, std::string::npos);
  tm.replace(at, call.size(), "setup_linear_model(np.zeros(4), np.zeros(1), A, B, state_names=\"y (m), theta (rad)\")");
  d.replace_step("task_model", tm);
  EXPECT_NE(error_of(d).find("state_names names 2 components, expected 4 (the rows of A)"), std::string::npos)
      << error_of(d);
}

TEST_F(DesignCompiler, ShapeErrorNamesTemplateArgumentAndShapes) {
  Design d = balance();
  d.replace_step("task_controller", "task_controller = LQRController(task_model, np.eye(3), np.eye(1))\n");
  EXPECT_EQ(error_of(d),
            "step \"task_controller\", line 1, column 19: expected LQRController argument \"Q\" to be a matrix of "
            "shape (4, 4) (n x n), found a matrix of shape (3, 3)");
}

TEST_F(DesignCompiler, ConverterReturningTheWrongShapeIsRejected) {
  Design d = balance();
  d.replace_functions("task_converter",
                      "def x(measured_ee_pose):\n"
                      "    return measured_ee_pose[0:3]\n");
  EXPECT_EQ(error_of(d),
            "step \"task_converter\", line 1, column 1: expected def x to return a vector of shape (4,) (input port "
            "\"x\" of LQRController), found a vector of shape (3,)");
}

TEST_F(DesignCompiler, ConverterForAnUnknownPortIsRejected) {
  Design d = balance();
  d.replace_functions("tracking_converter",
                      "def target_twists(measured_ee_twist):\n"
                      "    return measured_ee_twist\n");
  EXPECT_EQ(error_of(d),
            "step \"tracking_converter\", line 9, column 1: expected a def named after an input port of "
            "PoseForceController (target_pose, target_twist, wrench), found def target_twists; did you mean "
            "\"target_twist\"?");
}

TEST_F(DesignCompiler, MissingConverterIsRejected) {
  Design d = balance();
  d.replace_step("tracking_converter",
                 "def wrench(task_u):\n"
                 "    return np.array([0, 0, 0, 0, task_u[0], 0])\n");
  EXPECT_EQ(error_of(d),
            "step \"tracking_converter\", line 1, column 1: expected a def target_pose(...) for input port "
            "\"target_pose\" of PoseForceController (shape (6,)), found no def target_pose");
}

TEST_F(DesignCompiler, ConverterParameterMustBeAMeasurement) {
  Design d = balance();
  d.replace_functions("tracking_converter",
                      "def wrench(task_force):\n"
                      "    return np.zeros(6)\n");
  const std::string e = error_of(d);
  EXPECT_NE(e.find("step \"tracking_converter\", line 4, column 1: expected parameters of def wrench that are "
                   "measurement names ("),
            std::string::npos)
      << e;
  EXPECT_NE(e.find("task_u), found \"task_force\""), std::string::npos) << e;
}

TEST_F(DesignCompiler, StepMustAssignItsVariable) {
  Design d = balance();
  d.replace_step("tracking_model", "model = setup_arm_model(arm_type)\n");
  EXPECT_EQ(error_of(d),
            "step \"tracking_model\", line 1, column 1: expected an assignment \"tracking_model = ...\", found "
            "assignments to model");
}

TEST(Design, ReplaceFunctionsReplacesOnlyTheNamedDefs) {
  Design d = Design::blank();
  d.replace_step("tracking_converter",
                 "import numpy as np\n"
                 "\n"
                 "# the pose to hold\n"
                 "def target_pose(controller_parameters):\n"
                 "    return controller_parameters[\"initial_ee_pose\"]\n"
                 "\n"
                 "def wrench(task_u):\n"
                 "    return np.zeros(6)\n");
  d.replace_functions("tracking_converter",
                      "import math\n"
                      "def wrench(task_u):\n"
                      "    w = np.zeros(6)\n"
                      "    w[4] = task_u[0]\n"
                      "    return w\n"
                      "def target_twist(measured_ee_twist):\n"
                      "    return np.zeros(6)\n");
  EXPECT_EQ(d.text("tracking_converter"),
            "import numpy as np\n"
            "import math\n"
            "\n"
            "# the pose to hold\n"
            "def target_pose(controller_parameters):\n"
            "    return controller_parameters[\"initial_ee_pose\"]\n"
            "\n"
            "def wrench(task_u):\n"
            "    w = np.zeros(6)\n"
            "    w[4] = task_u[0]\n"
            "    return w\n"
            "\n"
            "def target_twist(measured_ee_twist):\n"
            "    return np.zeros(6)\n");
  EXPECT_THROW(d.replace_functions("task_model", "x = 1\n"), InputError);
  EXPECT_THROW(d.replace_functions("task_converter", "def x(:\n"), lang::LangError);
  EXPECT_THROW(d.replace_step("controller", "x = 1\n"), InputError);
}

TEST(Design, CanonicalTextIsStable) {
  Design a = Design::blank();
  a.replace_step("task_controller", "task_controller = None   \n\n\n");
  const Design b = Design::blank();
  EXPECT_EQ(a.canonical_text(), b.canonical_text());
  EXPECT_EQ(b.canonical_text(),
            "# --- step: task_model ---\n"
            "task_model = setup_placeholder_model()\n"
            "# --- step: tracking_model ---\n"
            "tracking_model = setup_arm_model(arm_type)\n"
            "# --- step: task_controller ---\n"
            "task_controller = None\n"
            "# --- step: tracking_controller ---\n"
            "tracking_controller = IdentityController(tracking_model)\n"
            "# --- step: task_converter ---\n"
            "# --- step: tracking_converter ---\n"
            "def tau(measured_arm_position):\n"
            "    return np.zeros(len(measured_arm_position))\n"
            "# --- step: metrics ---\n");
}

TEST_F(DesignCompiler, CanonicalTextReadsBackToTheSameDesign) {
  const Design d = balance();
  const Design back = Design::from_canonical_text(d.canonical_text(), "design.py");
  EXPECT_EQ(back.canonical_text(), d.canonical_text());
  for (const std::string& step : Design::step_names()) EXPECT_EQ(back.text(step), d.text(step)) << step;
}

TEST(Design, MalformedDesignFilesAreNamedWithTheLine) {
  const std::string text = Design::blank().canonical_text();
  testing::expect_throw_containing<InputError>([&] { Design::from_canonical_text("x = 1\n" + text, "d.py"); },
                                               {"d.py: line 1", "before any design text"});
  std::string swapped = text;
  swapped.replace(swapped.find("tracking_model ---"), 14, "trackin_model");
  testing::expect_throw_containing<InputError>([&] { Design::from_canonical_text(swapped, "d.py"); },
                                               {"d.py: line 3", "expected the header of step \"tracking_model\"",
                                                "found \"trackin_model\""});
  const std::string truncated = text.substr(0, text.find("# --- step: metrics ---"));
  testing::expect_throw_containing<InputError>([&] { Design::from_canonical_text(truncated, "d.py"); },
                                               {"ends before the header of step \"metrics\""});
}

}  // namespace
}  // namespace mcv::synth
