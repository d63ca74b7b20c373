#include "controllers/template.h"

#include <yaml-cpp/yaml.h>

#include <stdexcept>

#include "controllers/arm_controllers.h"
#include "controllers/linear_controllers.h"
#include "controllers/model_templates.h"
#include "controllers/safe_controller.h"
#include "controllers/trajectory_mpc.h"
#include "controllers/path_controllers.h"
#include "core/error.h"
#include "core/suggest.h"

namespace mcv::controllers {

const char* to_string(TemplateCategory c) { return c == TemplateCategory::kModel ? "model" : "controller"; }

// ---- arguments ----------------------------------------------------------------------------------------------

void TemplateArguments::require_present(const std::string& name) const {
  require(has(name), template_name() + ": missing required argument \"" + name + "\"");
}

Eigen::VectorXd TemplateArguments::vector(const std::string& name) const {
  require_present(name);
  return vector_arg(name);
}

Eigen::MatrixXd TemplateArguments::matrix(const std::string& name) const {
  require_present(name);
  return matrix_arg(name);
}

double TemplateArguments::number(const std::string& name) const {
  require_present(name);
  return number_arg(name);
}

const std::string& TemplateArguments::string(const std::string& name) const {
  require_present(name);
  return string_arg(name);
}

const Model& TemplateArguments::model(const std::string& name) const {
  require_present(name);
  return model_arg(name);
}

const models::SceneSpec& TemplateArguments::scene(const std::string& name) const {
  require_present(name);
  return scene_arg(name);
}

Eigen::VectorXd TemplateArguments::vector(const std::string& name, const Eigen::VectorXd& fallback) const {
  return has(name) ? vector_arg(name) : fallback;
}

Eigen::MatrixXd TemplateArguments::matrix(const std::string& name, const Eigen::MatrixXd& fallback) const {
  return has(name) ? matrix_arg(name) : fallback;
}

double TemplateArguments::number(const std::string& name, double fallback) const {
  return has(name) ? number_arg(name) : fallback;
}

// ---- factories ----------------------------------------------------------------------------------------------

namespace {

// The factory of kind F of `t`, whose category must be `category`; a registration bug otherwise.
template <typename F>
const F& factory_of(const TemplateInfo& t, TemplateCategory category) {
  if (t.category != category || !t.has_factory()) {
    throw std::logic_error("template " + t.name + " (" + to_string(t.category) + ") has no " +
                           to_string(category) + " factory");
  }
  return std::get<F>(t.factory);
}

}  // namespace

bool TemplateInfo::has_factory() const {
  const bool set = std::visit([](const auto& f) { return static_cast<bool>(f); }, factory);
  return set && std::holds_alternative<ModelFactory>(factory) == (category == TemplateCategory::kModel);
}

Model TemplateInfo::make_model(const TemplateArguments& args) const {
  return factory_of<ModelFactory>(*this, TemplateCategory::kModel)(args);
}

ControllerMaker TemplateInfo::make_controller(const TemplateArguments& args) const {
  return factory_of<ControllerFactory>(*this, TemplateCategory::kController)(args);
}

// ---- registry -----------------------------------------------------------------------------------------------

const std::vector<TemplateInfo>& template_registry() {
  // Each description is owned by the class that implements the template; this list only orders them.
  static const std::vector<TemplateInfo> registry = [] {
    std::vector<TemplateInfo> all = model_template_infos();
    for (const TemplateInfo* t :
         {&LqrController::template_info(), &PidController::template_info(), &PoseForceController::template_info(),
          &CartesianStiffnessController::template_info(), &JointStiffnessController::template_info(),
          &IdentityController::template_info(), &KinematicTrajectoryMpc::template_info(),
          &SafeController::template_info(), &CartesianInterpolationController::template_info()}) {
      all.push_back(*t);
    }
    return all;
  }();
  return registry;
}

const TemplateInfo& find_template(const std::string& name) {
  std::vector<std::string> names;
  for (const TemplateInfo& t : template_registry()) {
    if (t.name == name) return t;
    names.push_back(t.name);
  }
  const std::string hint = did_you_mean(name, names);
  throw InputError("unknown template \"" + name + "\"" + (hint.empty() ? "" : "; " + hint) + " (templates: " +
                   join_names(names) + ")");
}

namespace {

Json argument_json(const ArgumentSpec& a) {
  Json j = {{"name", a.name}, {"type", a.type}, {"shape", a.shape}, {"doc", a.doc}};
  j["default"] = a.default_value.empty() ? Json(nullptr) : Json(a.default_value);
  return j;
}

Json port_json(const PortSpec& p) {
  return {{"name", p.name}, {"shape", p.shape}, {"doc", p.doc}, {"optional", p.optional}};
}

void emit_arguments(YAML::Emitter& out, const char* key, const std::vector<ArgumentSpec>& args) {
  out << YAML::Key << key << YAML::Value << YAML::BeginSeq;
  for (const ArgumentSpec& a : args) {
    out << YAML::BeginMap << YAML::Key << "name" << YAML::Value << a.name << YAML::Key << "type" << YAML::Value
        << a.type;
    if (!a.shape.empty()) out << YAML::Key << "shape" << YAML::Value << a.shape;
    out << YAML::Key << "default" << YAML::Value;
    if (a.default_value.empty()) {
      out << YAML::Null;
    } else {
      out << YAML::DoubleQuoted << a.default_value;
    }
    out << YAML::Key << "doc" << YAML::Value << a.doc << YAML::EndMap;
  }
  out << YAML::EndSeq;
}

void emit_ports(YAML::Emitter& out, const char* key, const std::vector<PortSpec>& ports) {
  out << YAML::Key << key << YAML::Value << YAML::BeginSeq;
  for (const PortSpec& p : ports) {
    out << YAML::BeginMap << YAML::Key << "name" << YAML::Value << p.name << YAML::Key << "shape" << YAML::Value
        << YAML::DoubleQuoted << p.shape << YAML::Key << "doc" << YAML::Value << p.doc;
    if (p.optional) out << YAML::Key << "optional" << YAML::Value << true;
    out << YAML::EndMap;
  }
  out << YAML::EndSeq;
}

}  // namespace

Json catalogue_json() {
  Json list = Json::array();
  for (const TemplateInfo& t : template_registry()) {
    Json j = {{"name", t.name},
              {"category", to_string(t.category)},
              {"description", t.description},
              {"model_kind", t.model_kind},
              {"obligations", t.obligations}};
    j["arguments"] = Json::array();
    for (const auto& a : t.arguments) j["arguments"].push_back(argument_json(a));
    j["parameters"] = Json::array();
    for (const auto& a : t.parameters) j["parameters"].push_back(argument_json(a));
    j["inputs"] = Json::array();
    for (const auto& p : t.inputs) j["inputs"].push_back(port_json(p));
    j["outputs"] = Json::array();
    for (const auto& p : t.outputs) j["outputs"].push_back(port_json(p));
    list.push_back(j);
  }
  return {{"templates", list}};
}

std::string catalogue_yaml() {
  YAML::Emitter out;
  out << YAML::BeginMap << YAML::Key << "templates" << YAML::Value << YAML::BeginSeq;
  for (const TemplateInfo& t : template_registry()) {
    out << YAML::BeginMap;
    out << YAML::Key << "name" << YAML::Value << t.name;
    out << YAML::Key << "category" << YAML::Value << to_string(t.category);
    out << YAML::Key << "description" << YAML::Value << t.description;
    out << YAML::Key << "model_kind" << YAML::Value << t.model_kind;
    emit_arguments(out, "arguments", t.arguments);
    if (t.category == TemplateCategory::kController) {
      emit_ports(out, "inputs", t.inputs);
      emit_ports(out, "outputs", t.outputs);
    }
    if (!t.parameters.empty()) emit_arguments(out, "parameters", t.parameters);
    out << YAML::Key << "obligations" << YAML::Value << YAML::Flow << t.obligations;
    out << YAML::EndMap;
  }
  out << YAML::EndSeq << YAML::EndMap;
  return std::string(out.c_str()) + "\n";
}

}  // namespace mcv::controllers
