#pragma once
// From design text to a running control system (ARCHITECTURE.md "The data, end to end"):
//   Design (text per step) -> compile_design -> CompiledDesign{exec::ControlSystem, models, ...}.
//
// Strategy steps (task_model, tracking_model, task_controller, tracking_controller) run in that order in one
// growing global scope; each must assign the variable named after its step (intermediate names such as A, B, Q
// are allowed and visible to later steps). task_controller may be None (no task controller). Template
// constructors are the registry's names (controllers/template.h) with positional or keyword arguments per
// TemplateInfo::arguments, plus its tunable parameters as keywords; the names `arm_type` (the task's robot,
// e.g. "kinova_gen3") and `object_info` (the task's scene objects) are defined for every step.
//
// Converter steps hold one def per input port of their controller, named as the port, whose parameters are
// measurement names (measurement_names()) and, in the tracking converter, `task_<port>` for each output port of
// the task controller. Each def returns the port's value: a vector of the port's size (a number for a size-1
// port). Every required input port needs a def; optional ports may be left out. Each def is evaluated once on the
// context's sample measurements at compile time, and the result's shape is checked.
//
// The ControlSystem's converters call the compiled defs with read-only measurement dicts built from
// models::Measurements (measurement_value()). Compiled programs and their global environments are immutable and
// shared; each call has its own locals, so the converters are pure and may be called from many threads at once.
//
// Every problem is a lang::LangError naming the step, line and column, what was expected and what was found.

#include <Eigen/Dense>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "controllers/model_templates.h"
#include "exec/control_system.h"
#include "exec/task_spec.h"
#include "lang/evaluator.h"
#include "models/plant.h"
#include "synth/design.h"

namespace mcv::synth {

struct CompileContext {
  models::ArmType robot = models::ArmType::kKinovaGen3;
  models::SceneSpec scene;  // object_info
  // Measurements at the task's initial state: the converters are evaluated on them to check their shapes.
  models::Measurements sample;
  // controller_parameters offered to converters (read-only dict of vectors), e.g. "initial_ee_pose" (6) and
  // "initial_arm_position" (n_arm): constants of the run, so converters stay pure functions of their inputs.
  std::map<std::string, Eigen::VectorXd> controller_parameters;
  lang::Limits limits;  // evaluation bounds of every block and converter call
};

// The context of `task`: its robot and scene, and sample measurements and controller_parameters
// ("initial_ee_pose", "initial_arm_position") from a plant at the task's initial state.
// Throws mcv::InputError as models::Plant and TaskSpec::apply_initial_state do.
CompileContext make_compile_context(const exec::TaskSpec& task);

// Names converter parameters may take, in prompt order: measured_arm_position, measured_arm_velocity,
// measured_ee_pose, measured_ee_twist, measured_ee_wrench, measured_joint_states, measured_body_poses,
// measured_body_velocities, controller_parameters.
const std::vector<std::string>& measurement_names();

// The read-only value of measurement `name`: vectors for the arm and end-effector entries;
// measured_joint_states {joint: {"positions": vector, "velocities": vector}}; measured_body_poses and
// measured_body_velocities {body: vector (6)}; controller_parameters {name: vector}. Throws InputError for a
// name not in measurement_names().
lang::Value measurement_value(const std::string& name, const models::Measurements& y,
                              const std::map<std::string, Eigen::VectorXd>& controller_parameters);

// Every registered template constructor as a native function, plus `arm_type` and `object_info` from the
// context. Model templates return model objects (attributes of linear models: A, B, C, D, x0, u0, n_states,
// n_inputs, n_outputs; every model: kind); controller templates return controller objects (attributes
// input_ports, output_ports; LQRController also K). Arguments are checked against TemplateInfo: type, and
// symbolic shapes ("n x n", "m", "6", "n_arm") with sizes bound by the model argument or by the first argument
// that uses a symbol; a bad argument is reported as an ArgumentError naming the template, the argument, the
// expected type and shape and what was found.
//
// Template queries (issue 15): model quantities any designer may ask for in the design language, computed from
// the task's robot at its start configuration (never from the designer's knowledge of the task file):
//   arm_inertia_along(axis)  the arm's operational-space inertia in kg along the unit world direction `axis`
//                            (3-vector, normalised here) with the other five end-effector axes held:
//                            e' Lambda e, Lambda = (J M^-1 J')^-1 (exec::arm_inertia_along(...).held); what a
//                            force along that axis at the end effector accelerates besides the objects.
lang::Builtins make_template_builtins(const CompileContext& context);

// What the strategy steps chose, once they evaluate and their objects have the right kinds (the data-flow
// dialogue shows the ports to the designer).
struct StrategySummary {
  struct Port {
    std::string name;
    int size = 0;
    bool optional = false;
  };
  std::string task_model_kind;               // controllers::model_kind
  std::string task_controller_template;      // "" when task_controller is None
  std::vector<Port> task_inputs, task_outputs;
  std::string tracking_controller_template;
  std::vector<Port> tracking_inputs;
};

// Evaluates only the strategy steps (task_model, tracking_model, task_controller, tracking_controller) and checks
// the kinds of their objects, as compile_design does, without the converters. Throws lang::LangError.
StrategySummary check_strategy(const Design& design, const CompileContext& context);

struct CompiledDesign {
  // The control system that is verified and executed (immutable; shared by the verifier's workers and the
  // executor).
  std::shared_ptr<const exec::ControlSystem> system;
  controllers::Model task_model;
  controllers::Model tracking_model;
  std::string task_controller_template;      // registry name, "" when there is no task controller
  std::string tracking_controller_template;  // registry name
  std::vector<std::string> metrics;          // def names of the metrics step
  // The metrics' values at y, in the order of `metrics` (pure; callable from many threads). Throws
  // lang::LangError when a metric fails at y.
  std::function<std::vector<double>(const models::Measurements& y)> evaluate_metrics;
  std::vector<std::string> task_converter_defs;      // input ports of the task controller wired by a def
  std::vector<std::string> tracking_converter_defs;  // input ports of the tracking controller wired by a def
  std::string canonical_text;                // Design::canonical_text() of the compiled design
};

// Compiles and wires `design`. Throws lang::LangError for every problem in the design text (see above).
CompiledDesign compile_design(const Design& design, const CompileContext& context);

}  // namespace mcv::synth
