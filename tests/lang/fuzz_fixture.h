#pragma once
// The small builtin registry and measurement dictionary that the design-language fuzz test
// (tests/lang/fuzz_test.cc) and the libFuzzer target (fuzz/fuzz_lang.cc) run programs against: a native
// constructor with keywords (LQR), an enum constant, an object with an attribute, and the measurement layout of
// the balance skill (a pole pin, the end-effector pose, a task control).

#include <Eigen/Dense>
#include <memory>
#include <optional>
#include <string>

#include "lang/evaluator.h"

namespace mcv::lang::fuzz_fixture {

class Gain : public Object {
 public:
  std::string type_name() const override { return "Gain"; }
  std::optional<Value> attribute(const std::string& name) const override {
    if (name == "k") return Value::number(2.0);
    return std::nullopt;
  }
};

inline Builtins registry() {
  Builtins b;
  NativeFunction lqr;
  lqr.name = "LQR";
  lqr.min_args = 2;
  lqr.max_args = 4;
  lqr.params = {"A", "B", "Q", "R"};
  lqr.fn = [](const CallArgs& a) {
    const Eigen::MatrixXd A = a.positional[0].to_matrix("LQR argument A");
    if (A.rows() != A.cols()) throw mcv::InputError("LQR: A must be square");
    return Value::object(std::make_shared<Gain>());
  };
  b.functions["LQR"] = lqr;
  b.constants["ControlMode.FORCE"] = Value::object(std::make_shared<EnumValue>("ControlMode", "FORCE"));
  b.constants["gain"] = Value::object(std::make_shared<Gain>());
  return b;
}

inline Value measurements() {
  Value::Dict pole = {{"positions", Value::vector(Eigen::VectorXd::Constant(1, 0.1))},
                      {"velocities", Value::vector(Eigen::VectorXd::Constant(1, -0.2))}};
  Value::Dict m = {{"measured_joint_states", Value::dict({{"PolePin", Value::dict(pole, true)}}, true)},
                   {"measured_ee_pose", Value::vector(Eigen::VectorXd::LinSpaced(6, 0.0, 0.5))},
                   {"task_u", Value::vector(Eigen::VectorXd::Constant(1, 2.5))}};
  return Value::dict(m, true);
}

}  // namespace mcv::lang::fuzz_fixture
