// Fuzzer of the design language: lexer, parser, checker (compile) and evaluator (run, call) on arbitrary text.
// The builtins are a small registry like the real one (a native constructor with keywords, an enum constant, an
// object with an attribute); the step limit is small so that every input is cheap.

#include "fuzz/fuzz_util.h"
#include "lang/evaluator.h"

namespace {

using namespace mcv::lang;

class Gain : public Object {
 public:
  std::string type_name() const override { return "Gain"; }
  std::optional<Value> attribute(const std::string& name) const override {
    if (name == "k") return Value::number(2.0);
    return std::nullopt;
  }
};

Builtins registry() {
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

Value measurements() {
  Value::Dict pole = {{"positions", Value::vector(Eigen::VectorXd::Constant(1, 0.1))},
                      {"velocities", Value::vector(Eigen::VectorXd::Constant(1, -0.2))}};
  Value::Dict m = {{"measured_joint_states", Value::dict({{"PolePin", Value::dict(pole, true)}}, true)},
                   {"measured_ee_pose", Value::vector(Eigen::VectorXd::LinSpaced(6, 0.0, 0.5))},
                   {"task_u", Value::vector(Eigen::VectorXd::Constant(1, 2.5))}};
  return Value::dict(m, true);
}

void call_all(const Program& p, const Environment& env, const Limits& limits) {
  for (const auto& fn : p.functions()) {
    for (int variant = 0; variant < 2; ++variant) {
      try {
        if (variant == 0) {
          call(p, env, fn, {measurements()});
        } else {
          call(p, env, fn, {Value::number(0.5)}, {{"x", Value::vector(Eigen::VectorXd::Ones(3))}});
        }
      } catch (const mcv::Error&) {
      }
    }
    if (const Value* f = env.find(fn)) {
      try {
        call_value(*f, env, {measurements()}, {}, limits);
      } catch (const mcv::Error&) {
      }
    }
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const Builtins builtins = registry();
  CompileOptions opts;
  opts.limits.max_steps = 20000;
  opts.globals = {"external"};
  try {
    const Program p = compile(mcv::fuzz::text_of(data, size), "fuzz", builtins, opts);
    Environment env;
    env.globals["external"] = Value::number(1.0);
    env = run(p, env);
    (void)p.top_level_names();
    call_all(p, env, opts.limits);
  } catch (const LangError& e) {
    if (e.line() < 1 || e.column() < 1 || e.step() != "fuzz") std::abort();  // every LangError has a location
  } catch (const mcv::Error&) {
  }
  return 0;
}
