#pragma once
// The template registry: every model and controller template is described once, by the class that implements it,
// and the catalogue shown to designers (YAML) and to programs (JSON) is generated from these descriptions
// (ARCHITECTURE.md "Templates"), so prompts and code cannot drift apart.

#include <string>
#include <vector>

#include "core/io.h"

namespace mcv::controllers {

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
