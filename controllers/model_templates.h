#pragma once
// Model templates (ARCHITECTURE.md "Templates"): what task and tracking controllers are designed on.
//   setup_linear_model(x0, u0, A, B, C, D)           x' = A (x - x0) + B (u - u0),  y = C (x - x0) + D (u - u0)
//   setup_arm_model(arm_type)                        the arm alone (Simbody plant of its URDF)
//   setup_arm_with_objects_model(arm_type, objects)  the arm with the scene's objects (e.g. the cart-pole)
//   setup_placeholder_model()                        no model (for templates that need none)
// Only models/plant.h is used here: no Simbody type.

#include <Eigen/Dense>
#include <memory>
#include <string>
#include <variant>
#include <vector>

#include "controllers/template.h"
#include "models/plant.h"

namespace mcv::controllers {

// A continuous-time linear model about the operating point (x0, u0). Sizes: x0 n, u0 m, A n x n, B n x m,
// C p x n, D p x m.
struct LinearModel {
  Eigen::VectorXd x0, u0;
  Eigen::MatrixXd A, B, C, D;
  // Names with units of the state and input components as the design declares them (labels for reports and
  // plots only; empty when not declared).
  std::vector<std::string> state_names, input_names;
  int n_states() const { return static_cast<int>(A.rows()); }
  int n_inputs() const { return static_cast<int>(B.cols()); }
  int n_outputs() const { return static_cast<int>(C.rows()); }
};

// The arm, with or without the scene's objects, as a description from which per-worker plants are built.
struct ArmModel {
  models::PlantSpec spec;    // spec.scene empty for setup_arm_model
  bool with_objects = false;
  // A new plant of this model (gravity on, URDF joint damping on, no weld), at the reference configuration.
  std::unique_ptr<models::Plant> make_plant() const;
};

struct PlaceholderModel {};

// Model = std::variant<LinearModel, ArmModel, PlaceholderModel> (declared in controllers/template.h).
// "linear" | "arm" | "arm_with_objects" | "placeholder"
std::string model_kind(const Model& m);

// Validates sizes and finiteness and returns the model. C and D may be empty (0 x 0): then C = I (n x n) and
// D = 0 (n x m), i.e. the whole state is measured. Throws mcv::InputError naming the argument and the expected
// and found sizes ("setup_linear_model: B has 3 rows, expected 4 (the rows of A)").
LinearModel setup_linear_model(const Eigen::VectorXd& x0, const Eigen::VectorXd& u0, const Eigen::MatrixXd& A,
                               const Eigen::MatrixXd& B, const Eigen::MatrixXd& C = Eigen::MatrixXd(),
                               const Eigen::MatrixXd& D = Eigen::MatrixXd());

// arm_type: "kinova_gen3" | "franka_panda" (throws mcv::InputError listing them otherwise).
ArmModel setup_arm_model(const std::string& arm_type);
// object_info: the scene objects (cart-pole, boxes) that the model includes.
ArmModel setup_arm_with_objects_model(const std::string& arm_type, const models::SceneSpec& object_info);
PlaceholderModel setup_placeholder_model();

// Registry descriptions of the four model templates, in catalogue order.
std::vector<TemplateInfo> model_template_infos();

}  // namespace mcv::controllers
