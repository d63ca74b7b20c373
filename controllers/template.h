#pragma once
// The template registry: every model and controller template is described once, by the class that implements it,
// and the catalogue shown to designers (YAML) and to programs (JSON) is generated from these descriptions
// (ARCHITECTURE.md "Templates"), so prompts and code cannot drift apart.

#include <Eigen/Core>
#include <functional>
#include <memory>
#include <string>
#include <variant>
#include <vector>

#include "core/io.h"

namespace mcv::models {
struct SceneSpec;
}  // namespace mcv::models

namespace mcv::controllers {

// Declared here so that a registry entry can name what its factory builds; defined in model_templates.h and
// controller.h, which include this header.
struct LinearModel;
struct ArmModel;
struct PlaceholderModel;
using Model = std::variant<LinearModel, ArmModel, PlaceholderModel>;
class Controller;

// One constructor argument or tunable parameter. `type` is a designer-facing type name ("matrix", "vector",
// "string", "bool", "float", "int", "model", "ObjectInfo"); `shape` is symbolic ("n x n", "6", "m", "" for scalars);
// `default_value` is the literal shown in the catalogue, empty when the argument is required.
struct ArgumentSpec {
  std::string name;
  std::string type;
  std::string shape;
  std::string default_value;
  std::string doc;
};

// One input or output port. `optional` inputs may be left unwired (the doc says what is assumed then).
struct PortSpec {
  std::string name;
  std::string shape;
  std::string doc;
  bool optional = false;
};

enum class TemplateCategory { kModel, kController };
const char* to_string(TemplateCategory c);  // "model" | "controller"

// The arguments of one template call, already checked against its TemplateInfo (type, shape, model kind), in a
// form free of the designer language: factories read them by name, whoever parsed them (the design compiler,
// a test). Optional arguments and tunable parameters may be absent; the getters without a fallback are for
// required ones and throw mcv::InputError naming the template and the argument when it is absent.
class TemplateArguments {
 public:
  virtual ~TemplateArguments() = default;

  virtual bool has(const std::string& name) const = 0;
  // The template these arguments are for (messages name it).
  virtual const std::string& template_name() const = 0;

  Eigen::VectorXd vector(const std::string& name) const;
  Eigen::MatrixXd matrix(const std::string& name) const;
  double number(const std::string& name) const;
  const std::string& string(const std::string& name) const;
  const Model& model(const std::string& name) const;
  const models::SceneSpec& scene(const std::string& name) const;

  // `fallback` when the argument is absent.
  Eigen::VectorXd vector(const std::string& name, const Eigen::VectorXd& fallback) const;
  Eigen::MatrixXd matrix(const std::string& name, const Eigen::MatrixXd& fallback) const;
  double number(const std::string& name, double fallback) const;

 protected:
  // The value of a present argument (precondition: has(name)).
  virtual Eigen::VectorXd vector_arg(const std::string& name) const = 0;
  virtual Eigen::MatrixXd matrix_arg(const std::string& name) const = 0;
  virtual double number_arg(const std::string& name) const = 0;
  virtual const std::string& string_arg(const std::string& name) const = 0;
  virtual const Model& model_arg(const std::string& name) const = 0;
  virtual const models::SceneSpec& scene_arg(const std::string& name) const = 0;

 private:
  // Throws mcv::InputError unless has(name).
  void require_present(const std::string& name) const;
};

// Builds a model template's model from its arguments.
using ModelFactory = std::function<Model(const TemplateArguments&)>;
// Builds a fresh, independent controller on each call: a compiled design makes its own controllers from it, and
// the instance a designer's expression produced answers port queries (controllers are deterministic functions of
// their arguments, so every instance is the same).
using ControllerMaker = std::function<std::unique_ptr<Controller>()>;
// Reads a controller template's arguments and returns its maker. Argument errors the controller's constructor
// detects surface when the maker is first called.
using ControllerFactory = std::function<ControllerMaker(const TemplateArguments&)>;

struct TemplateInfo {
  std::string name;                      // e.g. "LQRController"
  TemplateCategory category = TemplateCategory::kController;
  std::string description;
  std::vector<ArgumentSpec> arguments;   // constructor arguments, in call order
  std::vector<PortSpec> inputs;
  std::vector<PortSpec> outputs;
  std::string model_kind;                // model it needs: "linear", "arm", "arm | arm_with_objects", "none"; for a
                                         // model template, the kind it produces
  std::vector<ArgumentSpec> parameters;  // tunable parameters (retuned in the parameter dialogue)
  std::vector<std::string> obligations;  // proof obligations it brings: riccati, model_stability, ...
  // How it is built: a ModelFactory for a model template, a ControllerFactory for a controller template.
  std::variant<ModelFactory, ControllerFactory> factory;

  // True when `factory` is set and of the kind `category` needs.
  bool has_factory() const;
  // The factory's result for `args`. Throw std::logic_error when has_factory() is false or the category is the
  // other one (a registration bug), and mcv::InputError as the factory does for bad arguments.
  Model make_model(const TemplateArguments& args) const;
  ControllerMaker make_controller(const TemplateArguments& args) const;
};

// All templates, model templates first, each exactly once, in catalogue order.
const std::vector<TemplateInfo>& template_registry();

// The template named `name`; throws mcv::InputError listing the registered names when there is none.
const TemplateInfo& find_template(const std::string& name);

// The catalogue: a YAML document {templates: [{name, category, description, model_kind, arguments: [...],
// inputs: [...], outputs: [...], parameters: [...], obligations: [...]}]} and the same as JSON.
std::string catalogue_yaml();
Json catalogue_json();

}  // namespace mcv::controllers
