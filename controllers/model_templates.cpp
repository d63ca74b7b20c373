#include "controllers/model_templates.h"

#include <sstream>

#include "core/error.h"

namespace mcv::controllers {
namespace {

std::string size_text(const Eigen::MatrixXd& m) {
  std::ostringstream s;
  s << m.rows() << " x " << m.cols();
  return s.str();
}

void require_finite(const Eigen::MatrixXd& m, const std::string& name) {
  require(m.allFinite(), "setup_linear_model: " + name + " has a non-finite entry");
}

void require_shape(const Eigen::MatrixXd& m, Eigen::Index rows, Eigen::Index cols, const std::string& name,
                   const std::string& why) {
  require(m.rows() == rows && m.cols() == cols,
          "setup_linear_model: " + name + " is " + size_text(m) + ", expected " + std::to_string(rows) + " x " +
              std::to_string(cols) + " (" + why + ")");
}

// "y (m), theta (rad)" -> {"y (m)", "theta (rad)"}; empty for an absent or blank argument; exactly `count`
// names otherwise.
std::vector<std::string> component_names(const TemplateArguments& a, const std::string& name, int count,
                                         const std::string& of) {
  if (!a.has(name)) return {};
  const std::string& text = a.string(name);
  if (text.find_first_not_of(" \t") == std::string::npos) return {};
  std::vector<std::string> out;
  std::stringstream in(text);
  for (std::string part; std::getline(in, part, ',');) {
    const auto b = part.find_first_not_of(" \t"), e = part.find_last_not_of(" \t");
    require(b != std::string::npos, "setup_linear_model: " + name + " has an empty name (\"" + text + "\")");
    out.push_back(part.substr(b, e - b + 1));
  }
  require(static_cast<int>(out.size()) == count,
          "setup_linear_model: " + name + " names " + std::to_string(out.size()) + " components, expected " +
              std::to_string(count) + " (" + of + ")");
  return out;
}

Model make_linear_model(const TemplateArguments& a) {
  // Empty C and D: the whole state is the output (see setup_linear_model).
  LinearModel m = setup_linear_model(a.vector("x0"), a.vector("u0"), a.matrix("A"), a.matrix("B"),
                                     a.matrix("C", Eigen::MatrixXd()), a.matrix("D", Eigen::MatrixXd()));
  m.state_names = component_names(a, "state_names", m.n_states(), "the rows of A");
  m.input_names = component_names(a, "input_names", m.n_inputs(), "the columns of B");
  return m;
}

Model make_arm_model(const TemplateArguments& a) { return setup_arm_model(a.string("arm_type")); }

Model make_arm_with_objects_model(const TemplateArguments& a) {
  return setup_arm_with_objects_model(a.string("arm_type"), a.scene("object_info"));
}

Model make_placeholder_model(const TemplateArguments&) { return setup_placeholder_model(); }

}  // namespace

std::unique_ptr<models::Plant> ArmModel::make_plant() const {
  models::PlantSpec s = spec;
  s.options.gravity = true;
  s.options.weld_end_effector = false;
  return std::make_unique<models::Plant>(s);
}

std::string model_kind(const Model& m) {
  if (std::holds_alternative<LinearModel>(m)) return "linear";
  if (const auto* arm = std::get_if<ArmModel>(&m)) return arm->with_objects ? "arm_with_objects" : "arm";
  return "placeholder";
}

LinearModel setup_linear_model(const Eigen::VectorXd& x0, const Eigen::VectorXd& u0, const Eigen::MatrixXd& A,
                               const Eigen::MatrixXd& B, const Eigen::MatrixXd& C, const Eigen::MatrixXd& D) {
  const Eigen::Index n = A.rows();
  require(n > 0, "setup_linear_model: A is empty, expected n x n with n >= 1");
  require_shape(A, n, n, "A", "square");
  require(B.rows() == n && B.cols() > 0, "setup_linear_model: B is " + size_text(B) + ", expected " +
                                             std::to_string(n) + " x m with m >= 1 (n = the rows of A)");
  const Eigen::Index m = B.cols();
  require(x0.size() == n, "setup_linear_model: x0 has " + std::to_string(x0.size()) + " entries, expected " +
                              std::to_string(n) + " (the rows of A)");
  require(u0.size() == m, "setup_linear_model: u0 has " + std::to_string(u0.size()) + " entries, expected " +
                              std::to_string(m) + " (the columns of B)");
  LinearModel model;
  model.x0 = x0;
  model.u0 = u0;
  model.A = A;
  model.B = B;
  if (C.size() == 0 && D.size() == 0) {
    model.C = Eigen::MatrixXd::Identity(n, n);
    model.D = Eigen::MatrixXd::Zero(n, m);
  } else {
    require(C.cols() == n && C.rows() > 0, "setup_linear_model: C is " + size_text(C) + ", expected p x " +
                                               std::to_string(n) + " (n = the rows of A)");
    require_shape(D, C.rows(), m, "D", "p = the rows of C, m = the columns of B");
    model.C = C;
    model.D = D;
  }
  require_finite(model.A, "A");
  require_finite(model.B, "B");
  require_finite(model.C, "C");
  require_finite(model.D, "D");
  require_finite(model.x0, "x0");
  require_finite(model.u0, "u0");
  return model;
}

ArmModel setup_arm_model(const std::string& arm_type) {
  ArmModel model;
  model.spec.arm = models::arm_type_from_name(arm_type);
  model.with_objects = false;
  return model;
}

ArmModel setup_arm_with_objects_model(const std::string& arm_type, const models::SceneSpec& object_info) {
  ArmModel model;
  model.spec.arm = models::arm_type_from_name(arm_type);
  model.spec.scene = object_info;
  model.with_objects = true;
  return model;
}

PlaceholderModel setup_placeholder_model() { return {}; }

std::vector<TemplateInfo> model_template_infos() {
  std::vector<TemplateInfo> infos;
  {
    TemplateInfo t;
    t.name = "setup_linear_model";
    t.category = TemplateCategory::kModel;
    t.description =
        "Continuous-time linear model about an operating point: x' = A (x - x0) + B (u - u0), "
        "y = C (x - x0) + D (u - u0). The task model of LQR designs.";
    t.arguments = {{"x0", "vector", "n", "", "operating-point state"},
                   {"u0", "vector", "m", "", "operating-point input"},
                   {"A", "matrix", "n x n", "", "state matrix"},
                   {"B", "matrix", "n x m", "", "input matrix"},
                   {"C", "matrix", "p x n", "identity", "output matrix (the whole state when omitted)"},
                   {"D", "matrix", "p x m", "zeros", "feedthrough matrix"},
                   {"state_names", "string", "", "\"\"",
                    "comma-separated names with units of the n state components, e.g. \"y (m), theta (rad), "
                    "y' (m/s), theta' (rad/s)\"; labels for reports and plots only"},
                   {"input_names", "string", "", "\"\"",
                    "comma-separated names with units of the m inputs, e.g. \"F (N)\"; labels only"}};
    t.model_kind = "linear";
    t.obligations = {"model_fidelity"};
    t.factory = ModelFactory(make_linear_model);
    infos.push_back(t);
  }
  {
    TemplateInfo t;
    t.name = "setup_arm_model";
    t.category = TemplateCategory::kModel;
    t.description =
        "The robot arm alone: rigid-body dynamics from its URDF (mass matrix, Coriolis and gravity, Jacobians, "
        "effort limits). The tracking model of arm controllers.";
    t.arguments = {{"arm_type", "string", "", "", "\"kinova_gen3\" or \"franka_panda\""}};
    t.model_kind = "arm";
    t.factory = ModelFactory(make_arm_model);
    infos.push_back(t);
  }
  {
    TemplateInfo t;
    t.name = "setup_arm_with_objects_model";
    t.category = TemplateCategory::kModel;
    t.description =
        "The robot arm with the scene's objects (e.g. the cart-pole welded to the end effector, static boxes); "
        "object joints appear after the arm joints and are unactuated.";
    t.arguments = {{"arm_type", "string", "", "", "\"kinova_gen3\" or \"franka_panda\""},
                   {"object_info", "ObjectInfo", "", "", "the task's scene objects"}};
    t.model_kind = "arm_with_objects";
    t.factory = ModelFactory(make_arm_with_objects_model);
    infos.push_back(t);
  }
  {
    TemplateInfo t;
    t.name = "setup_placeholder_model";
    t.category = TemplateCategory::kModel;
    t.description = "No model, for controllers that need none (e.g. PIDController).";
    t.model_kind = "placeholder";
    t.factory = ModelFactory(make_placeholder_model);
    infos.push_back(t);
  }
  return infos;
}

}  // namespace mcv::controllers
