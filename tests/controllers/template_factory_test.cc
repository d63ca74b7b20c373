// The factories of the template registry, driven through TemplateArguments alone (no designer language): every
// entry has the factory its category needs, each template builds from arguments derived from its own
// description, a missing required argument is named, and absent optional arguments keep the documented defaults.

#include <gtest/gtest.h>

#include <limits>
#include <map>
#include <stdexcept>

#include "controllers/arm_controllers.h"
#include "controllers/linear_controllers.h"
#include "controllers/template.h"
#include "core/error.h"

namespace mcv::controllers {
namespace {

// Template arguments held in maps, one per kind of value, as a test sets them.
class MapArguments final : public TemplateArguments {
 public:
  explicit MapArguments(std::string template_name) : template_name_(std::move(template_name)) {}

  void set_vector(const std::string& name, const Eigen::VectorXd& v) { vectors_[name] = v; }
  void set_matrix(const std::string& name, const Eigen::MatrixXd& m) { matrices_[name] = m; }
  void set_number(const std::string& name, double x) { numbers_[name] = x; }
  void set_string(const std::string& name, const std::string& s) { strings_[name] = s; }
  void set_model(const std::string& name, const Model& m) { models_.insert_or_assign(name, m); }
  void set_scene(const std::string& name, const models::SceneSpec& s) { scenes_[name] = s; }
  void erase(const std::string& name) {
    vectors_.erase(name);
    matrices_.erase(name);
    numbers_.erase(name);
    strings_.erase(name);
    models_.erase(name);
    scenes_.erase(name);
  }

  bool has(const std::string& name) const override {
    return vectors_.count(name) + matrices_.count(name) + numbers_.count(name) + strings_.count(name) +
               models_.count(name) + scenes_.count(name) > 0;
  }
  const std::string& template_name() const override { return template_name_; }

 protected:
  Eigen::VectorXd vector_arg(const std::string& name) const override { return vectors_.at(name); }
  Eigen::MatrixXd matrix_arg(const std::string& name) const override { return matrices_.at(name); }
  double number_arg(const std::string& name) const override { return numbers_.at(name); }
  const std::string& string_arg(const std::string& name) const override { return strings_.at(name); }
  const Model& model_arg(const std::string& name) const override { return models_.at(name); }
  const models::SceneSpec& scene_arg(const std::string& name) const override { return scenes_.at(name); }

 private:
  std::string template_name_;
  std::map<std::string, Eigen::VectorXd> vectors_;
  std::map<std::string, Eigen::MatrixXd> matrices_;
  std::map<std::string, double> numbers_;
  std::map<std::string, std::string> strings_;
  std::map<std::string, Model> models_;
  std::map<std::string, models::SceneSpec> scenes_;
};

// Sizes of the symbolic shapes: a double integrator (n = 2 states, m = 1 input, p = 2 outputs) and the Gen3.
const std::map<std::string, int> kSizes = {{"n", 2}, {"m", 1}, {"p", 2}, {"n_arm", 7}};

int size_of(const std::string& token) { return kSizes.count(token) ? kSizes.at(token) : std::stoi(token); }

LinearModel double_integrator() {
  return setup_linear_model(Eigen::Vector2d::Zero(), Eigen::VectorXd::Zero(1),
                            (Eigen::Matrix2d() << 0, 1, 0, 0).finished(), Eigen::Vector2d(0, 1));
}

// A model of the first kind in `kinds` ("arm | arm_with_objects" -> an arm model).
Model model_of_kind(const std::string& kinds) {
  const std::string kind = kinds.substr(0, kinds.find(' '));
  if (kind == "linear") return double_integrator();
  if (kind == "arm") return setup_arm_model("kinova_gen3");
  if (kind == "arm_with_objects") return setup_arm_with_objects_model("kinova_gen3", {});
  return setup_placeholder_model();
}

// Sets a valid value for the argument `a` of `t`: identities for square matrices (positive definite weights),
// ones elsewhere (nonzero gains).
void set_valid(const TemplateInfo& t, const ArgumentSpec& a, MapArguments* args) {
  if (a.type == "model") {
    args->set_model(a.name, model_of_kind(t.model_kind));
  } else if (a.type == "matrix") {
    const auto x = a.shape.find(" x ");
    const int rows = size_of(a.shape.substr(0, x)), cols = size_of(a.shape.substr(x + 3));
    args->set_matrix(a.name, rows == cols ? Eigen::MatrixXd(Eigen::MatrixXd::Identity(rows, cols))
                                          : Eigen::MatrixXd(Eigen::MatrixXd::Ones(rows, cols)));
  } else if (a.type == "vector") {
    args->set_vector(a.name, Eigen::VectorXd::Ones(size_of(a.shape)));
  } else if (a.type == "string") {
    args->set_string(a.name, "kinova_gen3");
  } else if (a.type == "ObjectInfo") {
    args->set_scene(a.name, {});
  } else if (a.type == "float") {
    args->set_number(a.name, 1.0);
  } else {
    FAIL() << t.name << "." << a.name << ": no test value for type " << a.type;
  }
}

// The required arguments of `t` (those without a default), each set to a valid value; for a template whose
// arguments include a choice between groups (CartesianInterpolationController: waypoints or an arc), the first
// group too.
MapArguments required_arguments(const TemplateInfo& t) {
  MapArguments args(t.name);
  for (const ArgumentSpec& a : t.arguments)
    if (a.default_value.empty()) set_valid(t, a, &args);
  if (t.name == "CartesianInterpolationController") args.set_matrix("waypoints", Eigen::MatrixXd::Zero(2, 6));
  return args;
}

std::unique_ptr<Controller> build(const std::string& name, const MapArguments& args) {
  return find_template(name).make_controller(args)();
}

TEST(TemplateFactory, EveryEntryHasTheFactoryOfItsCategory) {
  for (const TemplateInfo& t : template_registry()) EXPECT_TRUE(t.has_factory()) << t.name;
  const TemplateInfo& lqr = find_template("LQRController");
  const TemplateInfo& linear = find_template("setup_linear_model");
  EXPECT_THROW(lqr.make_model(required_arguments(lqr)), std::logic_error);
  EXPECT_THROW(linear.make_controller(required_arguments(linear)), std::logic_error);
  TemplateInfo unset = lqr;
  unset.factory = ControllerFactory();
  EXPECT_FALSE(unset.has_factory());
  EXPECT_THROW(unset.make_controller(required_arguments(lqr)), std::logic_error);
}

TEST(TemplateFactory, EachControllerBuildsFreshInstancesOfItsTemplate) {
  for (const TemplateInfo& t : template_registry()) {
    if (t.category != TemplateCategory::kController) continue;
    const ControllerMaker make = t.make_controller(required_arguments(t));
    const std::unique_ptr<Controller> a = make(), b = make();
    ASSERT_NE(a, nullptr) << t.name;
    EXPECT_EQ(a->info().name, t.name);
    EXPECT_NE(a.get(), b.get()) << t.name;
  }
}

TEST(TemplateFactory, EachModelTemplateBuildsItsKind) {
  for (const TemplateInfo& t : template_registry()) {
    if (t.category == TemplateCategory::kModel) {
      EXPECT_EQ(model_kind(t.make_model(required_arguments(t))), t.model_kind) << t.name;
    }
  }
}

TEST(TemplateFactory, MissingRequiredArgumentIsNamed) {
  for (const TemplateInfo& t : template_registry()) {
    for (const ArgumentSpec& a : t.arguments) {
      if (!a.default_value.empty()) continue;
      MapArguments args = required_arguments(t);
      args.erase(a.name);
      try {
        if (t.category == TemplateCategory::kModel) {
          t.make_model(args);
        } else {
          t.make_controller(args)();
        }
        ADD_FAILURE() << t.name << " built without " << a.name;
      } catch (const InputError& e) {
        EXPECT_EQ(std::string(e.what()), t.name + ": missing required argument \"" + a.name + "\"");
      }
    }
  }
}

TEST(TemplateFactory, AbsentOptionalArgumentsKeepTheDefaults) {
  MapArguments pid("PIDController");
  pid.set_vector("kp", Eigen::Vector2d(1, 2));
  const auto p = build("PIDController", pid);
  const PidGains& g = dynamic_cast<const PidController&>(*p).gains();
  const double inf = std::numeric_limits<double>::infinity();
  EXPECT_EQ(g.ki, Eigen::Vector2d::Zero());
  EXPECT_EQ(g.kd, Eigen::Vector2d::Zero());
  EXPECT_EQ(g.u_min, Eigen::Vector2d::Constant(-inf));
  EXPECT_EQ(g.u_max, Eigen::Vector2d::Constant(inf));

  const MapArguments arm = required_arguments(find_template("PoseForceController"));
  const auto pf = build("PoseForceController", arm);
  const auto& pose_force = dynamic_cast<const PoseForceController&>(*pf);
  EXPECT_EQ(pose_force.mask(), Vector6d::Zero());
  EXPECT_EQ(pose_force.gains().pose_stiffness, PoseForceGains().pose_stiffness);
  EXPECT_EQ(pose_force.gains().pose_damping, PoseForceGains().pose_damping);
  EXPECT_EQ(pose_force.gains().nullspace_damping, PoseForceGains().nullspace_damping);

  const auto cs = build("CartesianStiffnessController", arm);
  const CartesianStiffnessGains& cg = dynamic_cast<const CartesianStiffnessController&>(*cs).gains();
  EXPECT_EQ(cg.cartesian_stiffness, CartesianStiffnessGains().cartesian_stiffness);
  EXPECT_EQ(cg.cartesian_damping, CartesianStiffnessGains().cartesian_damping);

  const MapArguments lqr = required_arguments(find_template("LQRController"));
  const auto l = build("LQRController", lqr);
  const auto& lq = dynamic_cast<const LqrController&>(*l);
  EXPECT_EQ(lq.discrete_period(), 0.0);
  EXPECT_EQ(lq.x0(), lq.model().x0);
  EXPECT_EQ(lq.u0(), lq.model().u0);
}

TEST(TemplateFactory, GivenOptionalArgumentsReachTheController) {
  MapArguments arm = required_arguments(find_template("PoseForceController"));
  const Vector6d mask = (Vector6d() << 0, 0, 0, 0, 0, 1).finished();
  const Vector6d stiffness = Vector6d::Constant(100.0);
  arm.set_vector("force_control_axis_mask", mask);
  arm.set_vector("pose_stiffness", stiffness);
  arm.set_number("nullspace_damping", 3.0);
  const auto pf = build("PoseForceController", arm);
  const auto& pose_force = dynamic_cast<const PoseForceController&>(*pf);
  EXPECT_EQ(pose_force.mask(), mask);
  EXPECT_EQ(pose_force.gains().pose_stiffness, stiffness);
  EXPECT_EQ(pose_force.gains().nullspace_damping, 3.0);

  MapArguments lqr = required_arguments(find_template("LQRController"));
  lqr.set_number("discrete_period", 0.01);
  EXPECT_EQ(dynamic_cast<const LqrController&>(*build("LQRController", lqr)).discrete_period(), 0.01);
}

}  // namespace
}  // namespace mcv::controllers
