#include "synth/design_compiler.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <functional>
#include <sstream>

#include "controllers/linear_controllers.h"
#include "controllers/model_templates.h"
#include "controllers/template.h"
#include "core/error.h"
#include "core/suggest.h"
#include "exec/reference_designs.h"
#include "lang/lang_error.h"

namespace mcv::synth {
namespace {

using controllers::ArgumentSpec;
using controllers::TemplateInfo;
using lang::ArgumentError;
using lang::LangError;
using lang::Value;

const std::vector<std::string> kStrategySteps = {"task_model", "tracking_model", "task_controller",
                                                 "tracking_controller"};

std::string join(const std::vector<std::string>& names) {
  std::string s;
  for (const std::string& n : names) s += (s.empty() ? "" : ", ") + n;
  return s;
}

bool contains(const std::vector<std::string>& v, const std::string& s) {
  return std::find(v.begin(), v.end(), s) != v.end();
}

// ---- objects of the language --------------------------------------------------------------------------------

class ModelObject final : public lang::Object {
 public:
  explicit ModelObject(controllers::Model m) : model(std::move(m)) {}
  std::string type_name() const override { return "model"; }
  std::string repr() const override { return "<" + controllers::model_kind(model) + " model>"; }
  std::vector<std::string> attribute_names() const override {
    if (std::holds_alternative<controllers::LinearModel>(model))
      return {"kind", "A", "B", "C", "D", "x0", "u0", "n_states", "n_inputs", "n_outputs"};
    return {"kind"};
  }
  std::optional<Value> attribute(const std::string& name) const override {
    if (name == "kind") return Value::string(controllers::model_kind(model));
    const auto* lin = std::get_if<controllers::LinearModel>(&model);
    if (!lin) return std::nullopt;
    if (name == "A") return Value::matrix(lin->A);
    if (name == "B") return Value::matrix(lin->B);
    if (name == "C") return Value::matrix(lin->C);
    if (name == "D") return Value::matrix(lin->D);
    if (name == "x0") return Value::vector(lin->x0);
    if (name == "u0") return Value::vector(lin->u0);
    if (name == "n_states") return Value::number(lin->n_states());
    if (name == "n_inputs") return Value::number(lin->n_inputs());
    if (name == "n_outputs") return Value::number(lin->n_outputs());
    return std::nullopt;
  }
  controllers::Model model;
};

class SceneObject final : public lang::Object {
 public:
  explicit SceneObject(models::SceneSpec s) : scene(std::move(s)) {}
  std::string type_name() const override { return "ObjectInfo"; }
  models::SceneSpec scene;
};

// A constructed controller template. `make` builds an identical, independent instance for the ControlSystem
// (controllers are deterministic functions of their arguments); `instance` answers port queries.
class ControllerObject final : public lang::Object {
 public:
  ControllerObject(std::string name, std::function<std::unique_ptr<controllers::Controller>()> make_fn)
      : template_name(std::move(name)), make(std::move(make_fn)), instance(make()) {}
  std::string type_name() const override { return template_name; }
  std::vector<std::string> attribute_names() const override {
    std::vector<std::string> a = {"input_ports", "output_ports"};
    if (dynamic_cast<const controllers::LqrController*>(instance.get())) a.push_back("K");
    return a;
  }
  std::optional<Value> attribute(const std::string& name) const override {
    auto ports = [](const std::vector<controllers::ResolvedPort>& ps) {
      Value::List l;
      for (const auto& p : ps) l.push_back(Value::string(p.name));
      return Value::list(std::move(l));
    };
    if (name == "input_ports") return ports(instance->input_ports());
    if (name == "output_ports") return ports(instance->output_ports());
    if (const auto* lqr = dynamic_cast<const controllers::LqrController*>(instance.get()); lqr && name == "K")
      return Value::matrix(lqr->K());
    return std::nullopt;
  }
  std::string template_name;
  std::function<std::unique_ptr<controllers::Controller>()> make;
  std::shared_ptr<const controllers::Controller> instance;
};

template <typename T>
const T* object_as(const Value& v) {
  return v.is_object() ? dynamic_cast<const T*>(v.as_object().get()) : nullptr;
}

// ---- template arguments -------------------------------------------------------------------------------------

// Arguments of one template call after type and shape checks, as the registry's factories read them.
class BoundArgs final : public controllers::TemplateArguments {
 public:
  BoundArgs(const TemplateInfo& t, int n_arm) : t_(t) { sizes_["n_arm"] = n_arm; }

  void bind(const lang::CallArgs& a) {
    std::vector<const ArgumentSpec*> specs;
    for (const ArgumentSpec& s : t_.arguments) specs.push_back(&s);
    for (const ArgumentSpec& s : t_.parameters)
      if (std::none_of(t_.arguments.begin(), t_.arguments.end(), [&](const ArgumentSpec& x) { return x.name == s.name; }))
        specs.push_back(&s);
    for (std::size_t i = 0; i < specs.size(); ++i) {
      const ArgumentSpec& s = *specs[i];
      const Value* v = i < t_.arguments.size() ? a.get(i, s.name) : a.keyword(s.name);
      if (!v || v->is_none()) continue;
      check(s, *v);
      values_[s.name] = *v;
    }
  }

  bool has(const std::string& name) const override { return values_.count(name) > 0; }
  const std::string& template_name() const override { return t_.name; }

 protected:
  Eigen::VectorXd vector_arg(const std::string& name) const override {
    return values_.at(name).to_vector(what(name));
  }
  Eigen::MatrixXd matrix_arg(const std::string& name) const override {
    return values_.at(name).to_matrix(what(name));
  }
  double number_arg(const std::string& name) const override { return values_.at(name).to_number(what(name)); }
  const std::string& string_arg(const std::string& name) const override { return values_.at(name).as_string(); }
  const controllers::Model& model_arg(const std::string& name) const override {
    return object_as<ModelObject>(values_.at(name))->model;
  }
  const models::SceneSpec& scene_arg(const std::string& name) const override {
    return object_as<SceneObject>(values_.at(name))->scene;
  }

 private:
  std::string what(const std::string& name) const { return t_.name + " argument \"" + name + "\""; }

  [[noreturn]] void fail(const ArgumentSpec& s, const std::string& expected, const Value& v,
                         const std::string& hint = "") const {
    throw ArgumentError{what(s.name) + " to be " + expected, v.describe(), hint};
  }

  // Checks `size` against symbol or literal `token`, binding an unbound symbol. Returns the expected text.
  bool check_dim(const std::string& token, long long size, std::string* text) {
    if (!token.empty() && std::all_of(token.begin(), token.end(), ::isdigit)) {
      *text += token;
      return std::stoll(token) == size;
    }
    auto it = sizes_.find(token);
    if (it == sizes_.end()) {
      sizes_[token] = static_cast<int>(size);
      *text += std::to_string(size);
      return true;
    }
    *text += std::to_string(it->second);
    return it->second == size;
  }

  void check(const ArgumentSpec& s, const Value& v) {
    const std::string& type = s.type;
    if (type == "model") {
      const ModelObject* m = object_as<ModelObject>(v);
      if (!m) fail(s, "a model (setup_linear_model, setup_arm_model, ...)", v);
      const std::string kind = controllers::model_kind(m->model);
      const bool any = t_.model_kind.empty() || t_.model_kind == "none";
      if (!any && (" | " + t_.model_kind + " | ").find(" | " + kind + " | ") == std::string::npos)
        fail(s, "a model of kind " + t_.model_kind, v, "this one is of kind " + kind);
      if (const auto* lin = std::get_if<controllers::LinearModel>(&m->model)) {
        sizes_["n"] = lin->n_states();
        sizes_["m"] = lin->n_inputs();
        sizes_["p"] = lin->n_outputs();
      }
    } else if (type == "ObjectInfo") {
      if (!object_as<SceneObject>(v)) fail(s, "the scene objects (object_info)", v);
    } else if (type == "string") {
      if (!v.is_string()) fail(s, "a string", v);
    } else if (type == "bool") {
      if (!v.is_bool()) fail(s, "True or False", v);
    } else if (type == "float" || type == "int") {
      if (!v.is_scalar() && !(v.is_array() && v.size() == 1)) fail(s, type == "int" ? "an integer" : "a number", v);
      const double x = v.to_number(what(s.name));
      if (type == "int" && x != std::floor(x)) fail(s, "an integer", v);
    } else if (type == "vector") {
      if (!(v.is_array() || v.is_list() || v.is_scalar())) fail(s, "a vector" + shape_words(s), v);
      const Eigen::VectorXd x = v.to_vector(what(s.name));
      std::string text;
      if (!s.shape.empty() && !check_dim(s.shape, x.size(), &text))
        fail(s, "a vector of shape (" + text + ",) (" + s.shape + ")", v);
    } else if (type == "matrix") {
      if (!(v.is_array() || v.is_list() || v.is_scalar())) fail(s, "a matrix" + shape_words(s), v);
      const Eigen::MatrixXd x = v.to_matrix(what(s.name));
      const auto pos = s.shape.find(" x ");
      if (pos != std::string::npos) {
        std::string text;
        const bool rows_ok = check_dim(s.shape.substr(0, pos), x.rows(), &text);
        text += ", ";
        const bool cols_ok = check_dim(s.shape.substr(pos + 3), x.cols(), &text);
        if (!rows_ok || !cols_ok) fail(s, "a matrix of shape (" + text + ") (" + s.shape + ")", v);
      }
    }
  }

  static std::string shape_words(const ArgumentSpec& s) { return s.shape.empty() ? "" : " (" + s.shape + ")"; }

  const TemplateInfo& t_;
  std::map<std::string, Value> values_;
  std::map<std::string, int> sizes_;
};

Value model_value(controllers::Model m) { return Value::object(std::make_shared<ModelObject>(std::move(m))); }

Value controller_value(const std::string& name, controllers::ControllerMaker make) {
  return Value::object(std::make_shared<ControllerObject>(name, std::move(make)));
}

// Builds the template `t` from checked arguments with its registry factory.
Value build(const TemplateInfo& t, const BoundArgs& a) {
  if (t.category == controllers::TemplateCategory::kModel) return model_value(t.make_model(a));
  return controller_value(t.name, t.make_controller(a));
}

lang::NativeFunction template_function(const TemplateInfo& t, int n_arm) {
  lang::NativeFunction f;
  f.name = t.name;
  for (const ArgumentSpec& s : t.arguments) f.params.push_back(s.name);
  for (const ArgumentSpec& s : t.parameters)
    if (!contains(f.params, s.name)) f.keywords.push_back(s.name);
  f.max_args = static_cast<int>(t.arguments.size());
  f.min_args = 0;
  while (f.min_args < f.max_args && t.arguments[f.min_args].default_value.empty()) ++f.min_args;
  f.fn = [&t, n_arm](const lang::CallArgs& a) {
    BoundArgs b(t, n_arm);
    b.bind(a);
    return build(t, b);
  };
  return f;
}

// ---- located errors -----------------------------------------------------------------------------------------

struct Location {
  int line = 1, column = 1;
};

// The last top-level assignment to `name` in `p`.
Location assignment_of(const lang::Program& p, const std::string& name) {
  Location loc;
  for (const auto& s : p.module().body)
    if (s->kind == lang::StmtKind::kAssign && !s->targets.empty() && s->targets[0]->kind == lang::ExprKind::kName &&
        s->targets[0]->text == name)
      loc = {s->line, s->column};
  return loc;
}

const lang::Stmt* def_of(const lang::Program& p, const std::string& name) {
  for (const auto& s : p.module().body)
    if (s->kind == lang::StmtKind::kDef && s->name == name) return s.get();
  return nullptr;
}

// ---- converters ---------------------------------------------------------------------------------------------

struct ConverterFunction {
  std::string port;
  int size = 0;
  std::vector<std::string> params;
  Location where;
};

// The values the parameters of converter and metric defs take: the task controller's outputs (task_<port>),
// controller_parameters (one read-only dict built at compile time: constant over a run, and copy-on-write keeps
// it immutable) and the measurements at y.
struct ParameterValues {
  std::map<std::string, Eigen::VectorXd> controller_parameters;
  Value parameters_value;

  void init(const CompileContext& ctx) {
    controller_parameters = ctx.controller_parameters;
    parameters_value = measurement_value("controller_parameters", ctx.sample, ctx.controller_parameters);
  }

  std::vector<std::pair<std::string, Value>> kwargs(const std::vector<std::string>& params,
                                                    const models::Measurements& y,
                                                    const controllers::PortValues& task = {}) const {
    std::vector<std::pair<std::string, Value>> out;
    for (const std::string& p : params) {
      auto t = task.find(p);
      if (t != task.end())
        out.emplace_back(p, Value::vector(t->second));
      else if (p == "controller_parameters")
        out.emplace_back(p, parameters_value);
      else
        out.emplace_back(p, measurement_value(p, y, controller_parameters));
    }
    return out;
  }
};

// A compiled converter step: immutable after construction, shared by every copy of the converter closures.
struct ConverterSet {
  std::string step;
  std::string controller;  // template name, for messages
  lang::Program program;
  lang::Environment env;
  std::vector<ConverterFunction> functions;
  ParameterValues values;

  // Evaluates every def; `task` holds the task controller's outputs as task_<port>.
  controllers::PortValues evaluate(const models::Measurements& y, const controllers::PortValues& task) const {
    controllers::PortValues out;
    for (const ConverterFunction& f : functions) {
      std::vector<std::pair<std::string, Value>> kwargs = values.kwargs(f.params, y, task);
      const Value v = lang::call(program, env, f.port, {}, std::move(kwargs));
      out[f.port] = port_vector(f, v);
    }
    return out;
  }

  Eigen::VectorXd port_vector(const ConverterFunction& f, const Value& v) const {
    Eigen::VectorXd x;
    bool ok = false;
    if (v.is_scalar()) {
      x = Eigen::VectorXd::Constant(1, v.as_number());
      ok = true;
    } else if (v.is_array() && (v.ndim() == 1 || v.array().cols() == 1)) {
      x = v.array().col(0);
      ok = true;
    } else if (v.is_list()) {
      try {
        x = v.to_vector(f.port);
        ok = true;
      } catch (const ArgumentError&) {
      }
    }
    const std::string shape = "(" + std::to_string(f.size) + ",)";
    if (!ok || x.size() != f.size)
      throw LangError(step, f.where.line, f.where.column,
                      "def " + f.port + " to return a vector of shape " + shape + " (input port \"" + f.port +
                          "\" of " + controller + ")" + (f.size == 1 ? " or a number" : ""),
                      v.describe());
    if (!x.allFinite())
      throw LangError(step, f.where.line, f.where.column, "def " + f.port + " to return finite values",
                      v.repr());
    return x;
  }
};

// A compiled metrics step: one def per metric, each returning a number.
struct MetricSet {
  lang::Program program;
  lang::Environment env;
  std::vector<ConverterFunction> functions;  // port = metric name
  ParameterValues values;

  std::vector<double> evaluate(const models::Measurements& y) const {
    std::vector<double> out;
    out.reserve(functions.size());
    for (const ConverterFunction& f : functions) {
      const Value v = lang::call(program, env, f.port, {}, values.kwargs(f.params, y));
      if (v.is_scalar()) {
        out.push_back(v.as_number());
      } else if (v.is_array() && v.size() == 1) {
        out.push_back(v.array()(0));
      } else {
        throw LangError("metrics", f.where.line, f.where.column, "def " + f.port + " to return a number",
                        v.describe());
      }
    }
    return out;
  }
};

std::shared_ptr<const ConverterSet> compile_converters(const std::string& step, const std::string& text,
                                                       const controllers::Controller* controller,
                                                       const std::vector<std::string>& task_ports,
                                                       const lang::Builtins& builtins,
                                                       const std::vector<std::string>& globals,
                                                       const lang::Environment& env, const CompileContext& ctx) {
  auto set = std::make_shared<ConverterSet>();
  set->step = step;
  set->controller = controller ? controller->info().name : "no task controller";
  set->values.init(ctx);
  lang::CompileOptions options;
  options.globals = globals;
  options.limits = ctx.limits;
  set->program = lang::compile(text, step, builtins, options);
  set->env = lang::run(set->program, env);

  std::vector<std::string> allowed = measurement_names();
  allowed.insert(allowed.end(), task_ports.begin(), task_ports.end());
  std::vector<std::string> port_names;
  if (controller)
    for (const auto& p : controller->input_ports()) port_names.push_back(p.name);
  for (const std::string& name : set->program.functions()) {
    const lang::Stmt* def = def_of(set->program, name);
    const Location where{def->line, def->column};
    if (!controller)
      throw LangError(step, where.line, where.column, "no task converter functions (task_controller is None)",
                      "def " + name);
    if (!contains(port_names, name))
      throw LangError(step, where.line, where.column,
                      "a def named after an input port of " + set->controller + " (" + join(port_names) + ")",
                      "def " + name, did_you_mean(name, port_names));
    for (const std::string& p : def->params)
      if (!contains(allowed, p))
        throw LangError(step, where.line, where.column,
                        "parameters of def " + name + " that are measurement names (" + join(allowed) + ")",
                        "\"" + p + "\"", did_you_mean(p, allowed));
    int size = 0;
    for (const auto& p : controller->input_ports())
      if (p.name == name) size = p.size;
    set->functions.push_back({name, size, def->params, where});
  }
  if (controller)
    for (const auto& p : controller->input_ports()) {
      const bool wired = std::any_of(set->functions.begin(), set->functions.end(),
                                     [&](const ConverterFunction& f) { return f.port == p.name; });
      if (!wired && !p.optional)
        throw LangError(step, 1, 1,
                        "a def " + p.name + "(...) for input port \"" + p.name + "\" of " + set->controller +
                            " (shape (" + std::to_string(p.size) + ",))",
                        "no def " + p.name);
    }
  return set;
}

Value vector_dict(const std::map<std::string, models::Vector6d>& m) {
  Value::Dict d;
  for (const auto& [k, v] : m) d[k] = Value::vector(v);
  return Value::dict(std::move(d), true);
}

}  // namespace

const std::vector<std::string>& measurement_names() {
  static const std::vector<std::string> names = {
      "measured_arm_position",  "measured_arm_velocity", "measured_ee_pose",
      "measured_ee_twist",      "measured_ee_wrench",    "measured_joint_states",
      "measured_body_poses",    "measured_body_velocities", "measured_grasp", "controller_parameters"};
  return names;
}

Value measurement_value(const std::string& name, const models::Measurements& y,
                        const std::map<std::string, Eigen::VectorXd>& controller_parameters) {
  if (name == "measured_arm_position") return Value::vector(y.arm_position);
  if (name == "measured_arm_velocity") return Value::vector(y.arm_velocity);
  if (name == "measured_ee_pose") return Value::vector(y.ee_pose);
  if (name == "measured_ee_twist") return Value::vector(y.ee_twist);
  if (name == "measured_ee_wrench") return Value::vector(y.ee_wrench);
  if (name == "measured_body_poses") return vector_dict(y.body_poses);
  if (name == "measured_body_velocities") return vector_dict(y.body_velocities);
  if (name == "measured_grasp")
    return Value::dict({{"held", Value::number(y.grasp_held)}, {"placed", Value::number(y.grasp_placed)}}, true);
  if (name == "measured_joint_states") {
    Value::Dict d;
    for (const auto& [k, js] : y.joint_states)
      d[k] = Value::dict({{"positions", Value::vector(js.positions)}, {"velocities", Value::vector(js.velocities)}},
                         true);
    return Value::dict(std::move(d), true);
  }
  if (name == "controller_parameters") {
    Value::Dict d;
    for (const auto& [k, v] : controller_parameters) d[k] = Value::vector(v);
    return Value::dict(std::move(d), true);
  }
  const std::string hint = did_you_mean(name, measurement_names());
  throw InputError("unknown measurement \"" + name + "\"" + (hint.empty() ? "" : "; " + hint) + " (measurements: " +
                   join(measurement_names()) + ")");
}

CompileContext make_compile_context(const exec::TaskSpec& task) {
  CompileContext c;
  c.robot = task.robot;
  c.scene = task.scene;
  models::Plant plant(task.plant_spec());
  task.apply_initial_state(plant);
  c.sample = plant.measurements();
  c.controller_parameters["initial_ee_pose"] = c.sample.ee_pose;
  c.controller_parameters["initial_arm_position"] = c.sample.arm_position;
  return c;
}

namespace {

lang::NativeFunction arm_inertia_query(const CompileContext& context) {
  lang::NativeFunction f;
  f.name = "arm_inertia_along";
  f.params = {"axis"};
  f.min_args = f.max_args = 1;
  const models::ArmType robot = context.robot;
  const Eigen::VectorXd q0 = context.sample.arm_position;
  f.fn = [robot, q0](const lang::CallArgs& a) {
    const Eigen::VectorXd axis = a.positional[0].to_vector("arm_inertia_along(axis)");
    if (axis.size() != 3 || !axis.allFinite() || axis.norm() < 1e-12)
      throw InputError("arm_inertia_along(axis): expected a non-zero finite world direction of 3 entries, found " +
                       std::to_string(axis.size()) + " entries");
    const controllers::ArmModel arm_model = controllers::setup_arm_model(models::to_string(robot));
    std::unique_ptr<models::Plant> arm = arm_model.make_plant();
    arm->set_q(q0);
    arm->set_qdot(Eigen::VectorXd::Zero(arm->nq()));
    return lang::Value::number(exec::arm_inertia_along(*arm, Eigen::Vector3d(axis.normalized())).held);
  };
  return f;
}

}  // namespace

lang::Builtins make_template_builtins(const CompileContext& context) {
  lang::Builtins b;
  b.functions["arm_inertia_along"] = arm_inertia_query(context);
  const int n_arm = static_cast<int>(context.sample.arm_position.size());
  for (const TemplateInfo& t : controllers::template_registry()) b.functions[t.name] = template_function(t, n_arm);
  b.constants["arm_type"] = Value::string(models::to_string(context.robot));
  b.constants["object_info"] = Value::object(std::make_shared<SceneObject>(context.scene));
  return b;
}

namespace {

// The strategy steps evaluated in one growing scope, with their objects checked.
struct StrategyScope {
  lang::Builtins builtins;
  lang::Environment env;
  std::vector<std::string> globals;
  const ModelObject* tracking_model = nullptr;
  const ControllerObject* task_controller = nullptr;  // null for None
  const ControllerObject* tracking_controller = nullptr;
};

void evaluate_strategy(const Design& design, const CompileContext& context, StrategyScope& s) {
  s.builtins = make_template_builtins(context);
  lang::CompileOptions options;
  options.limits = context.limits;
  std::map<std::string, Location> where;
  for (const std::string& step : kStrategySteps) {
    options.globals = s.globals;
    const lang::Program p = lang::compile(design.text(step), step, s.builtins, options);
    s.env = lang::run(p, std::move(s.env));
    for (const std::string& n : p.top_level_names())
      if (!contains(s.globals, n)) s.globals.push_back(n);
    const std::vector<std::string> names = p.top_level_names();
    if (!contains(names, step))
      throw LangError(step, 1, 1, "an assignment \"" + step + " = ...\"",
                      names.empty() ? "no assignment" : "assignments to " + join(names));
    where[step] = assignment_of(p, step);
  }
  auto located = [&](const std::string& step, const std::string& expected) {
    return LangError(step, where[step].line, where[step].column, expected, s.env.globals.at(step).describe());
  };
  const Value& task_model = s.env.globals.at("task_model");
  const Value& tracking_model = s.env.globals.at("tracking_model");
  const Value& task_ctrl = s.env.globals.at("task_controller");
  const Value& tracking_ctrl = s.env.globals.at("tracking_controller");
  if (!object_as<ModelObject>(task_model)) throw located("task_model", "a model template (e.g. setup_linear_model)");
  s.tracking_model = object_as<ModelObject>(tracking_model);
  if (!s.tracking_model || !std::holds_alternative<controllers::ArmModel>(s.tracking_model->model))
    throw located("tracking_model", "an arm model (setup_arm_model or setup_arm_with_objects_model)");
  s.task_controller = object_as<ControllerObject>(task_ctrl);
  if (!task_ctrl.is_none() && !s.task_controller)
    throw located("task_controller", "a controller template (e.g. LQRController) or None");
  s.tracking_controller = object_as<ControllerObject>(tracking_ctrl);
  const int n_arm = static_cast<int>(context.sample.arm_position.size());
  bool has_tau = false;
  if (s.tracking_controller)
    for (const auto& p : s.tracking_controller->instance->output_ports())
      has_tau = has_tau || (p.name == "tau" && p.size == n_arm);
  if (!has_tau)
    throw located("tracking_controller",
                  "a controller template with output port \"tau\" of " + std::to_string(n_arm) +
                      " joint torques (e.g. PoseForceController)");
}

std::vector<StrategySummary::Port> ports_of(const std::vector<controllers::ResolvedPort>& ports) {
  std::vector<StrategySummary::Port> out;
  for (const auto& p : ports) out.push_back({p.name, p.size, p.optional});
  return out;
}

}  // namespace

StrategySummary check_strategy(const Design& design, const CompileContext& context) {
  StrategyScope s;
  evaluate_strategy(design, context, s);
  StrategySummary out;
  out.task_model_kind = controllers::model_kind(object_as<ModelObject>(s.env.globals.at("task_model"))->model);
  if (s.task_controller) {
    out.task_controller_template = s.task_controller->template_name;
    out.task_inputs = ports_of(s.task_controller->instance->input_ports());
    out.task_outputs = ports_of(s.task_controller->instance->output_ports());
  }
  out.tracking_controller_template = s.tracking_controller->template_name;
  out.tracking_inputs = ports_of(s.tracking_controller->instance->input_ports());
  return out;
}

CompiledDesign compile_design(const Design& design, const CompileContext& context) {
  StrategyScope scope;
  evaluate_strategy(design, context, scope);
  const lang::Builtins& builtins = scope.builtins;
  const lang::Environment& env = scope.env;
  const std::vector<std::string>& globals = scope.globals;
  lang::CompileOptions options;
  options.limits = context.limits;
  const Value& task_model = env.globals.at("task_model");
  const ModelObject* tm = scope.tracking_model;
  const ControllerObject* task_obj = scope.task_controller;
  const ControllerObject* track_obj = scope.tracking_controller;

  // Converters: compiled, interface-checked and evaluated once on the sample measurements.
  std::vector<std::string> task_ports;
  if (task_obj)
    for (const auto& p : task_obj->instance->output_ports()) task_ports.push_back("task_" + p.name);
  const auto task_conv = compile_converters("task_converter", design.text("task_converter"),
                                            task_obj ? task_obj->instance.get() : nullptr, {}, builtins, globals,
                                            env, context);
  const auto track_conv = compile_converters("tracking_converter", design.text("tracking_converter"),
                                             track_obj->instance.get(), task_ports, builtins, globals, env, context);
  controllers::PortValues task_outputs;
  if (task_obj) {
    const controllers::PortValues inputs = task_conv->evaluate(context.sample, {});
    auto ws = task_obj->instance->make_workspace();
    const auto out = task_obj->instance->compute(context.sample, inputs, task_obj->instance->initial_state(), ws.get());
    for (const auto& [port, v] : out.outputs) task_outputs["task_" + port] = v;
  }
  track_conv->evaluate(context.sample, task_outputs);

  // Metrics: defs of measurements returning numbers, evaluated once on the sample measurements.
  auto metric_set = std::make_shared<MetricSet>();
  metric_set->values.init(context);
  if (!design.text("metrics").empty()) {
    options.globals = globals;
    metric_set->program = lang::compile(design.text("metrics"), "metrics", builtins, options);
    metric_set->env = lang::run(metric_set->program, env);
    for (const std::string& name : metric_set->program.functions()) {
      const lang::Stmt* def = def_of(metric_set->program, name);
      for (const std::string& p : def->params)
        if (!contains(measurement_names(), p))
          throw LangError("metrics", def->line, def->column,
                          "parameters of def " + name + " that are measurement names (" + join(measurement_names()) +
                              ")",
                          "\"" + p + "\"", did_you_mean(p, measurement_names()));
      metric_set->functions.push_back({name, 1, def->params, Location{def->line, def->column}});
    }
    metric_set->evaluate(context.sample);
  }
  std::vector<std::string> metrics;
  for (const ConverterFunction& f : metric_set->functions) metrics.push_back(f.port);
  std::vector<std::string> task_defs, tracking_defs;
  for (const ConverterFunction& f : task_conv->functions) task_defs.push_back(f.port);
  for (const ConverterFunction& f : track_conv->functions) tracking_defs.push_back(f.port);

  exec::TaskConverter task_fn;
  if (task_obj) task_fn = [task_conv](const models::Measurements& y) { return task_conv->evaluate(y, {}); };
  exec::TrackingConverter track_fn = [track_conv](const models::Measurements& y,
                                                  const controllers::PortValues& task) {
    return track_conv->evaluate(y, task);
  };
  std::optional<models::CarriedObject> carried;  // the grasp sensor's object (exec/control_system.h)
  for (const auto& e : context.scene.elements)
    if (!carried) carried = e->carried_object();
  return CompiledDesign{
      std::make_shared<const exec::ControlSystem>(task_obj ? task_obj->make() : nullptr, std::move(task_fn),
                                                  track_obj->make(), std::move(track_fn), std::move(carried)),
      object_as<ModelObject>(task_model)->model,
      tm->model,
      task_obj ? task_obj->template_name : "",
      track_obj->template_name,
      std::move(metrics),
      [metric_set](const models::Measurements& y) { return metric_set->evaluate(y); },
      std::move(task_defs),
      std::move(tracking_defs),
      design.canonical_text()};
}

}  // namespace mcv::synth
