// Tests of the design language: realistic converters, numpy semantics, templates and enums from a registry,
// purity, bounded cost, and errors pinned by message (step, line, column, expected, found).

#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "lang/evaluator.h"

namespace mcv::lang {
namespace {

// A template instance as the registry would hand it out: an opaque object with attribute access.
class FakeLqr : public Object {
 public:
  explicit FakeLqr(Eigen::MatrixXd k) : k_(std::move(k)) {}
  std::string type_name() const override { return "LQR"; }
  std::optional<Value> attribute(const std::string& name) const override {
    if (name == "K") return Value::matrix(k_);
    return std::nullopt;
  }
  std::vector<std::string> attribute_names() const override { return {"K"}; }

 private:
  Eigen::MatrixXd k_;
};

Builtins registry() {
  Builtins b;
  NativeFunction lqr;
  lqr.name = "LQR";
  lqr.min_args = 4;
  lqr.max_args = 4;
  lqr.params = {"A", "B", "Q", "R"};
  lqr.fn = [](const CallArgs& a) {
    const Eigen::MatrixXd A = a.positional[0].to_matrix("LQR argument A");
    const Eigen::MatrixXd B = a.positional[1].to_matrix("LQR argument B");
    if (A.rows() != A.cols()) throw ArgumentError{"LQR argument A square", a.positional[0].describe(), ""};
    if (B.rows() != A.rows())
      throw ArgumentError{"LQR argument B with " + std::to_string(A.rows()) + " rows", a.positional[1].describe(), ""};
    return Value::object(std::make_shared<FakeLqr>(Eigen::MatrixXd::Ones(B.cols(), A.rows())));
  };
  b.functions["LQR"] = lqr;
  b.constants["ControlMode.FORCE"] = Value::object(std::make_shared<EnumValue>("ControlMode", "FORCE"));
  b.constants["ControlMode.POSE"] = Value::object(std::make_shared<EnumValue>("ControlMode", "POSE"));
  return b;
}

Value measurements(double pole_angle) {
  Value::Dict pole = {{"positions", Value::vector(Eigen::VectorXd::Constant(1, pole_angle))},
                      {"velocities", Value::vector(Eigen::VectorXd::Constant(1, -0.2))}};
  Value::Dict joints = {{"PolePin", Value::dict(pole, true)}};
  Eigen::VectorXd pose(6), twist(6);
  pose << 0, 0, 0, 0.45, 0.1, 0.3;
  twist << 0, 0, 0, 0.0, 0.05, 0.0;
  Value::Dict m = {{"measured_joint_states", Value::dict(joints, true)},
                   {"measured_ee_pose", Value::vector(pose)},
                   {"measured_ee_twist", Value::vector(twist)},
                   {"task_u", Value::vector(Eigen::VectorXd::Constant(1, 2.5))}};
  return Value::dict(m, true);
}

// Compiles `source` as step "test", runs it, and returns the global `name`.
Value run_and_get(const std::string& source, const std::string& name = "r") {
  const Program p = compile(source, "test", registry());
  const Environment env = run(p, {});
  const Value* v = env.find(name);
  if (!v) throw std::runtime_error("no global " + name);
  return *v;
}

Value ev(const std::string& expression) { return run_and_get("import numpy as np\nr = " + expression + "\n"); }

std::string error_of(const std::string& source, const std::string& step = "task_converter",
                     const std::string& call_fn = "", Value arg = Value()) {
  try {
    const Program p = compile(source, step, registry());
    Environment env = run(p, {});
    if (!call_fn.empty()) call(p, env, call_fn, {arg});
  } catch (const LangError& e) {
    return e.what();
  }
  return "no error";
}

const char* kBalanceConverters = R"(import numpy as np

# Task state z = [x, theta, x_dot, theta_dot] from the measurements.
def task_converter(inputs):
    """Pole angle from the pin joint, cart from the end effector (index 4 = y)."""
    js = inputs["measured_joint_states"]
    theta = js["PolePin"]["positions"][0]
    theta_dot = measured = js["PolePin"]["velocities"][0]
    ee = inputs["measured_ee_pose"]
    x, x_dot = ee[4], inputs["measured_ee_twist"][4]
    state = np.array([x, theta, x_dot, theta_dot])
    return {"x": state}

def tracking_converter(inputs, gain=1.0):
    v = inputs["task_u"]
    wrench = np.zeros(6)
    wrench[4] = float(v[0]) * gain
    wrench[3:] += 0.0
    target = inputs["measured_ee_pose"].copy()
    target[0:3] = np.zeros(3)
    if abs(wrench[4]) > 2.0:
        mode = ControlMode.FORCE
    elif wrench[4] < -2.0:
        mode = ControlMode.FORCE
    else:
        mode = ControlMode.POSE
    return {"pose": target, "wrench": np.clip(wrench, -2.0, 2.0), "mode": mode}

A = np.array([[0, 0, 1, 0],
              [0, 0, 0, 1],
              [0, -0.5, 0, 0],
              [0, 21.6, 0, 0]])
B = np.array([[0], [0], [1], [-2.2]])
Q = np.diag([10.0, 100.0, 1.0, 10.0])
R = np.eye(1) * 0.1
controller = LQR(A=A, B=B, Q=Q, R=R)
)";

TEST(Lang, BalanceConverters) {
  const Program p = compile(kBalanceConverters, "task_converter", registry());
  EXPECT_EQ(p.functions(), (std::vector<std::string>{"task_converter", "tracking_converter"}));
  EXPECT_EQ(p.parameters("tracking_converter"), (std::vector<std::string>{"inputs", "gain"}));
  const Environment env = run(p, {});
  ASSERT_TRUE(env.find("controller"));
  EXPECT_EQ(env.find("controller")->describe(), "a LQR object");

  const Value out = call(p, env, "task_converter", {measurements(0.1)});
  ASSERT_TRUE(out.is_dict());
  const Value& x = out.as_dict().at("x");
  ASSERT_TRUE(x.is_array());
  EXPECT_EQ(x.shape_text(), "(4,)");
  EXPECT_DOUBLE_EQ(x.array()(0, 0), 0.1);   // ee y
  EXPECT_DOUBLE_EQ(x.array()(1, 0), 0.1);   // pole angle
  EXPECT_DOUBLE_EQ(x.array()(2, 0), 0.05);  // ee y velocity
  EXPECT_DOUBLE_EQ(x.array()(3, 0), -0.2);

  const Value t = call(p, env, "tracking_converter", {measurements(0.1)}, {{"gain", Value::number(0.5)}});
  const Value& w = t.as_dict().at("wrench");
  EXPECT_DOUBLE_EQ(w.array()(4, 0), 1.25);
  EXPECT_EQ(t.as_dict().at("mode").repr(), "ControlMode.POSE");
  const Value& pose = t.as_dict().at("pose");
  EXPECT_DOUBLE_EQ(pose.array()(3, 0), 0.45);
  EXPECT_DOUBLE_EQ(pose.array()(0, 0), 0.0);
  const Value t2 = call(p, env, "tracking_converter", {measurements(0.1)}, {{"gain", Value::number(4.0)}});
  EXPECT_DOUBLE_EQ(t2.as_dict().at("wrench").array()(4, 0), 2.0);  // clipped
  EXPECT_EQ(t2.as_dict().at("mode").repr(), "ControlMode.FORCE");

  // The caller's measurement dict is unchanged and the function is repeatable (pure).
  const Value again = call(p, env, "task_converter", {measurements(0.1)});
  EXPECT_EQ(again.repr(), out.repr());
}

TEST(Lang, NumpySemantics) {
  EXPECT_EQ(ev("np.array([1, 2, 3])[1:]").repr(), "array([2, 3])");
  EXPECT_EQ(ev("np.array([1, 2, 3, 4])[::-1]").repr(), "array([4, 3, 2, 1])");
  EXPECT_EQ(ev("np.array([1, 2, 3, 4])[-1]").repr(), "4");
  EXPECT_EQ(ev("np.array([1, 2, 3, 4])[-3:-1]").repr(), "array([2, 3])");
  EXPECT_EQ(ev("np.array([[1, 2, 3], [4, 5, 6]])[0, :]").repr(), "array([1, 2, 3])");
  EXPECT_EQ(ev("np.array([[1, 2, 3], [4, 5, 6]])[:, 1]").repr(), "array([2, 5])");
  EXPECT_EQ(ev("np.array([[1, 2, 3], [4, 5, 6]])[1]").repr(), "array([4, 5, 6])");
  EXPECT_EQ(ev("np.array([[1, 2, 3], [4, 5, 6]])[0:1, 1:]").repr(), "array([[2, 3]])");
  EXPECT_EQ(ev("np.array([[1, 2, 3], [4, 5, 6]])[-1, -1]").repr(), "6");
  // Broadcasting: scalar with array, row with matrix.
  EXPECT_EQ(ev("2 * np.ones(3) + 1").repr(), "array([3, 3, 3])");
  EXPECT_EQ(ev("np.array([[1, 2], [3, 4]]) + np.array([10, 20])").repr(), "array([[11, 22], [13, 24]])");
  EXPECT_EQ(ev("np.array([1.0, 4.0]) / 2").repr(), "array([0.5, 2])");
  // @ shapes: (2,2)@(2,) -> (2,), (2,)@(2,) -> scalar, (1,2)@(2,1) -> (1,1), .T
  EXPECT_EQ(ev("np.array([[1, 2], [3, 4]]) @ np.array([1, 1])").repr(), "array([3, 7])");
  EXPECT_EQ(ev("np.array([1, 2]) @ np.array([3, 4])").repr(), "11");
  EXPECT_EQ(ev("np.array([[1, 2]]) @ np.array([[3], [4]])").repr(), "array([[11]])");
  EXPECT_EQ(ev("np.array([[1, 2]]).T").shape_text(), "(2, 1)");
  EXPECT_EQ(ev("np.array([1, 2]).T").shape_text(), "(2,)");  // 1-D transpose is a no-op, as in numpy
  EXPECT_EQ(ev("np.array([1, 2]) @ np.array([[1, 0], [0, 2]])").repr(), "array([1, 4])");
  EXPECT_EQ(ev("np.dot(np.eye(2), np.array([5, 6]))").repr(), "array([5, 6])");
  // Construction and combination.
  EXPECT_EQ(ev("np.zeros((2, 3))").shape_text(), "(2, 3)");
  EXPECT_EQ(ev("np.zeros(3)").shape_text(), "(3,)");
  EXPECT_EQ(ev("np.diag([1, 2])").repr(), "array([[1, 0], [0, 2]])");
  EXPECT_EQ(ev("np.diag(np.array([[1, 2], [3, 4]]))").repr(), "array([1, 4])");
  EXPECT_EQ(ev("np.concatenate([np.zeros(2), np.ones(1)])").repr(), "array([0, 0, 1])");
  EXPECT_EQ(ev("np.hstack([np.zeros(2), 5])").repr(), "array([0, 0, 5])");
  EXPECT_EQ(ev("np.vstack([np.zeros(2), np.ones(2)])").repr(), "array([[0, 0], [1, 1]])");
  EXPECT_EQ(ev("np.concatenate([np.eye(2), np.ones((2, 1))], axis=1)").shape_text(), "(2, 3)");
  EXPECT_EQ(ev("np.transpose(np.zeros((2, 3)))").shape_text(), "(3, 2)");
  EXPECT_DOUBLE_EQ(ev("np.linalg.norm(np.array([3, 4]))").as_number(), 5.0);
  EXPECT_EQ(ev("np.clip(np.array([-2, 0.5, 2]), -1, 1)").repr(), "array([-1, 0.5, 1])");
  EXPECT_EQ(ev("np.maximum(np.array([1, 5]), 3)").repr(), "array([3, 5])");
  EXPECT_DOUBLE_EQ(ev("np.arctan2(1.0, 1.0) * 4").as_number(), M_PI);
  EXPECT_EQ(ev("np.sign(np.array([-3, 0, 2]))").repr(), "array([-1, 0, 1])");
  EXPECT_EQ(ev("np.zeros((2, 3)).shape").repr(), "[2, 3]");
  EXPECT_EQ(ev("np.array([1, 2, 3, 4]).reshape(2, 2)").repr(), "array([[1, 2], [3, 4]])");
  EXPECT_EQ(ev("np.array([[1, 2], [3, 4]]).flatten()").repr(), "array([1, 2, 3, 4])");
  // Python builtins.
  EXPECT_DOUBLE_EQ(ev("len(np.zeros((4, 2)))").as_number(), 4.0);
  EXPECT_DOUBLE_EQ(ev("max(1, 7, 3) + min([4, 2]) + abs(-1) + float('2.5')").as_number(), 12.5);
  EXPECT_DOUBLE_EQ(ev("round(2.5) + round(3.5) + int(-2.7)").as_number(), 2.0 + 4.0 - 2.0);  // half to even
  EXPECT_DOUBLE_EQ(ev("7 // 2 + (-7) % 3 + 2 ** 3 ** 2").as_number(), 3 + 2 + 512);
  EXPECT_EQ(ev("[1, 2] + [3]").repr(), "[1, 2, 3]");
  EXPECT_EQ(ev("'a' + 'b'").repr(), "\"ab\"");
  EXPECT_EQ(ev("1 < 2 < 3 and not False").repr(), "True");
  EXPECT_EQ(ev("0 or 'x'").repr(), "\"x\"");
  EXPECT_EQ(ev("1 if 2 > 3 else -1").repr(), "-1");
  EXPECT_DOUBLE_EQ(ev("math.sqrt(16) + math.pi - np.pi").as_number(), 4.0);
}

TEST(Lang, StatementsLoopsAndAssignment) {
  const char* src = R"(import numpy as np
v = np.zeros(4)
for i in range(4):
    v[i] = i * i
M = np.zeros((2, 3))
M[0, :] = [1, 2, 3]
M[:, 2] = 9
M[1, 0:2] = np.array([7, 8])
total = 0
for k in range(10, 0, -2):
    total += k
a, b = 1, 2
d = {"k": 1}
d["j"] = 2
items = []
items.append(5)
r = [v, M, total, a + b, d, items]
)";
  const Value r = run_and_get(src);
  const auto& l = r.as_list();
  EXPECT_EQ(l[0].repr(), "array([0, 1, 4, 9])");
  EXPECT_EQ(l[1].repr(), "array([[1, 2, 9], [7, 8, 9]])");
  EXPECT_EQ(l[2].repr(), "30");
  EXPECT_EQ(l[3].repr(), "3");
  EXPECT_EQ(l[4].repr(), "{\"j\": 2, \"k\": 1}");
  EXPECT_EQ(l[5].repr(), "[5]");
}

TEST(Lang, KeywordArgumentsOfDefs) {
  const char* src = "def f(a, b=2, c=3):\n    return [a, b, c]\nr = [f(1), f(1, c=9), f(c=5, a=0), f(1, 2, 3)]\n";
  EXPECT_EQ(run_and_get(src).repr(), "[[1, 2, 3], [1, 2, 9], [0, 2, 5], [1, 2, 3]]");
  EXPECT_EQ(error_of("def f(a, b=2):\n    return a\nr = f(b=1)\n"),
            "step \"task_converter\", line 3, column 5: expected a value for parameter \"a\" of f(a, b), found 0 "
            "arguments");
  EXPECT_EQ(error_of("def f(a, b=2):\n    return a\nr = f(1, a=1)\n"),
            "step \"task_converter\", line 3, column 5: expected f(a, b) with one value per argument, found "
            "argument \"a\" given twice");
}

TEST(Lang, LayoutCommentsAndContinuation) {
  const char* src = "x = 1 + \\\n    2\n"
                    "if x > 2:  # a comment\n"
                    "    y = [1,\n"
                    "  2]   # brackets continue the line whatever the indentation\n"
                    "\n"
                    "        # a comment line at any indentation\n"
                    "else:\n"
                    "\ty = 0\n"
                    "r = [x, y]";
  EXPECT_EQ(run_and_get(src).repr(), "[3, [1, 2]]");
  EXPECT_EQ(error_of("if True:\n    x = 1\n  y = 2\n"),
            "step \"task_converter\", line 3, column 3: expected an indentation of 0 spaces matching an enclosing "
            "block, found an indentation of 2");
  EXPECT_EQ(error_of("n = 3\nfor i in range(n):\n    x = i\n"),
            "step \"task_converter\", line 2, column 16: expected an integer literal, found \"n\"; the loop bound "
            "must be written as a number so that evaluation cost is known");
  EXPECT_EQ(error_of("s = 'abc\n"),
            "step \"task_converter\", line 1, column 5: expected the closing ' of this string, found end of line");
  EXPECT_EQ(error_of("x = [i for i in range(3)]\n"),
            "step \"task_converter\", line 1, column 8: expected \",\" or \"]\", found \"for\"; list "
            "comprehensions are not allowed; use a for loop");
}

TEST(Lang, ValueSemanticsKeepFunctionsPure) {
  const char* src = R"(import numpy as np
base = np.zeros(2)
def f(x):
    y = x
    y[0] = 5
    base = np.ones(2)
    return y
out = f(base)
r = [base, out]
)";
  const Value r = run_and_get(src);
  EXPECT_EQ(r.as_list()[0].repr(), "array([0, 0])");  // neither the argument nor the global changed
  EXPECT_EQ(r.as_list()[1].repr(), "array([5, 0])");
}

TEST(Lang, ErrorsAreLocatedAndActionable) {
  EXPECT_EQ(error_of("def task_converter(inputs):\n    pole_angle = 1.0\n    return pole_angel * 2\n"),
            "step \"task_converter\", line 3, column 12: expected a defined name, found \"pole_angel\"; "
            "did you mean \"pole_angle\"?");
  EXPECT_EQ(error_of("import numpy as np\nx = np.zeros(3, 4)\n"),
            "step \"task_converter\", line 2, column 5: expected np.zeros with at most 1 argument, found 2");
  EXPECT_EQ(error_of("def f(a, b):\n    return a\ny = f(1)\n"),
            "step \"task_converter\", line 3, column 5: expected a value for parameter \"b\" of f(a, b), found 1 "
            "arguments");
  EXPECT_EQ(error_of("import numpy as np\nA = np.eye(3)\nb = np.ones(2)\nc = A @ b\n"),
            "step \"task_converter\", line 4, column 5: expected operands of \"@\" with matching inner sizes "
            "((3, 3) @ (2,)), found 3 columns against 2 rows");
  EXPECT_EQ(error_of("import numpy as np\nv = np.zeros(3)\ny = v[3]\n"),
            "step \"task_converter\", line 3, column 5: expected an index in [-3, 3) for the vector of size 3, "
            "found index 3");
  EXPECT_EQ(error_of("import os\n"),
            "step \"task_converter\", line 1, column 1: expected \"import numpy as np\" or \"import math\", found "
            "import os; no other module is available (converters are pure and do no I/O)");
  EXPECT_EQ(error_of("x = 0\nwhile x < 3:\n    x = x + 1\n"),
            "step \"task_converter\", line 2, column 1: expected a statement (assignment, def, if, for, return or "
            "import), found \"while\"; while loops are not allowed (evaluation must be bounded); use \"for i in "
            "range(N)\" with a literal N");
  EXPECT_EQ(error_of("y = foo.bar + 1\n"),
            "step \"task_converter\", line 1, column 5: expected a defined name, found \"foo\" (in \"foo.bar\")");
  EXPECT_EQ(error_of("import numpy as np\ny = np.lnalg.norm([1])\n"),
            "step \"task_converter\", line 2, column 5: expected a function or constant of numpy that the language "
            "provides, found \"np.lnalg.norm\"; did you mean \"np.linalg.norm\"?");
  EXPECT_EQ(error_of("import numpy as np\nv = np.zeros(4)\nv[0:2] = np.ones(3)\n"),
            "step \"task_converter\", line 3, column 1: expected a value of shape (2,) (or a number) for this "
            "selection, found a vector of shape (3,)");
  EXPECT_EQ(error_of("K = [1, 2]\ndef f(x):\n    K[0] = x\n    return x\n"),
            "step \"task_converter\", line 3, column 5: expected a local variable to modify, found the global "
            "\"K\"; functions cannot modify globals; copy it first: K_local = K.copy()");
  EXPECT_EQ(error_of("def f(x):\n    global y\n    return x\n"),
            "step \"task_converter\", line 2, column 5: expected a statement (assignment, def, if, for, return or "
            "import), found \"global\"; functions are pure and cannot write globals; return the value instead");
  EXPECT_EQ(error_of("def f(x):\n    if x > 0:\n        y = 1\n    return y\n"),
            "step \"task_converter\", line 4, column 12: expected \"y\" to be assigned on every path before it is "
            "read, found a path where it is not assigned");
  EXPECT_EQ(error_of("x = y\ny = 1\n"),
            "step \"task_converter\", line 1, column 5: expected a defined name, found \"y\" before its "
            "assignment; \"y\" is first assigned at line 2; move that line up");
  EXPECT_EQ(error_of("return 1\n"), "step \"task_converter\", line 1, column 1: expected return inside a def, found "
                                    "return at top level");
  EXPECT_EQ(error_of("x = LQR(A=1, B=2, Q=3)\n"),
            "step \"task_converter\", line 1, column 5: expected LQR with at least 4 arguments, found 3 (missing "
            "\"R\")");
  EXPECT_EQ(error_of("x = LQR(A=1, B=2, Q=3, R=4, S=5)\n"),
            "step \"task_converter\", line 1, column 5: expected a keyword argument of LQR (A, B, Q, R), found "
            "\"S=\"");
  EXPECT_EQ(error_of("import numpy as np\nx = LQR(np.eye(2), np.ones((3, 1)), 1, 1)\n"),
            "step \"task_converter\", line 2, column 5: expected LQR argument B with 2 rows, found a matrix of "
            "shape (3, 1)");
  EXPECT_EQ(error_of("m = ControlMode.FORCE.speed\n"),
            "step \"task_converter\", line 1, column 5: expected an attribute of ControlMode, found \"speed\"");
  EXPECT_EQ(error_of("x = [1, 2\ny = 3\n"),
            "step \"task_converter\", line 1, column 5: expected a closing bracket for this \"[\", found end of text");
  EXPECT_EQ(error_of("x = [1, 2 y]\n"),
            "step \"task_converter\", line 1, column 11: expected \",\" or \"]\" in the list, found \"y\"");
  EXPECT_EQ(error_of("def f(x):\nreturn x\n"),
            "step \"task_converter\", line 2, column 1: expected an indented block, found \"return\"");
  EXPECT_EQ(error_of("x = 1\n  y = 2\n"),
            "step \"task_converter\", line 2, column 3: expected a statement at the indentation of the enclosing "
            "block, found indentation");
  EXPECT_EQ(error_of("print(1)\n"),
            "step \"task_converter\", line 1, column 1: expected an assignment \"name = ...\", found an expression "
            "whose value would be discarded; calls have no side effects here (no I/O such as print)");
  EXPECT_EQ(error_of("x = 1 / 0\n"), "step \"task_converter\", line 1, column 5: expected a non-zero divisor, found "
                                     "division by zero");
}

std::string compile_error(const std::string& source) {
  try {
    compile(source, "task_model", registry());
  } catch (const LangError& e) {
    return e.what();
  }
  return "no error";
}

// Shape errors that follow from the code alone are found before anything runs, also inside defs whose inputs
// are unknown: the checker tracks shapes of values whose contents it cannot know.
TEST(Lang, StaticShapeChecks) {
  EXPECT_EQ(compile_error("import numpy as np\n"
                          "def f(inputs):\n"
                          "    x = np.array([float(inputs[\"a\"]), float(inputs[\"b\"])])\n"
                          "    K = np.ones((1, 3))\n"
                          "    return K @ x\n"),
            "step \"task_model\", line 5, column 12: expected operands of \"@\" with matching inner sizes "
            "((1, 3) @ (2,)), found 3 columns against 2 rows");
  EXPECT_EQ(compile_error("import numpy as np\nA = np.eye(4)\ndef f(x):\n    u = np.zeros(2)\n    u[0:2] = A[0, 0:3]\n"
                          "    return u\n"),
            "step \"task_model\", line 5, column 5: expected a value of shape (2,) (or a number) for this selection, "
            "found a vector of shape (3,)");
  EXPECT_EQ(compile_error("import numpy as np\nB = np.zeros((4, 1))\nC = np.hstack([B, np.ones((3, 1))])\n"),
            "step \"task_model\", line 3, column 5: expected np.hstack of arrays whose row counts match, found "
            "shapes (4, 1) and (3, 1) (item 1)");
  EXPECT_EQ(compile_error("import numpy as np\ndef f(inputs):\n    p = np.zeros(3) + inputs[\"x\"]\n    return p[5]\n"),
            "no error");  // inputs["x"] may be an array of any shape: left to run time
  EXPECT_EQ(compile_error("import numpy as np\ndef f(s):\n    v = np.array([float(s), 2 * float(s), 0.0])\n    return v[3]\n"),
            "step \"task_model\", line 4, column 12: expected an index in [-3, 3) for the vector of size 3, found "
            "index 3");
  EXPECT_EQ(compile_error("import numpy as np\nA = np.ones((2, 2)) + np.ones(3)\n"),
            "step \"task_model\", line 2, column 5: expected operands of \"+\" with shapes that broadcast (equal "
            "sizes, or 1, counted from the right), found shapes (2, 2) and (3,)");
  // Loops, branches and unknown indices do not produce false alarms.
  EXPECT_EQ(compile_error("import numpy as np\nv = np.zeros(3)\nfor i in range(3):\n    v[i] = i\n"
                          "if v[0] > 1:\n    v = np.zeros(5)\nw = v[4] if len(v) > 4 else 0\n"),
            "no error");
}

TEST(Lang, RunTimeErrorsInsideConverters) {
  const char* src = R"(import numpy as np
def task_converter(inputs):
    pose = inputs["measured_ee_pose"]
    return pose[7]
def writes(inputs):
    inputs["measured_ee_pose"] = 0
    return 0
def missing(inputs):
    return inputs["measured_ee_pos"]
def matmul(inputs):
    return np.eye(3) @ inputs["measured_ee_pose"]
def truth(inputs):
    if inputs["measured_ee_pose"] > 0:
        return 1
    return 0
)";
  EXPECT_EQ(error_of(src, "task_converter", "task_converter", measurements(0.1)),
            "step \"task_converter\", line 4, column 12: expected an index in [-6, 6) for the vector of size 6, "
            "found index 7");
  EXPECT_EQ(error_of(src, "task_converter", "writes", measurements(0.1)),
            "step \"task_converter\", line 6, column 5: expected a writable dict, found a read-only measurement "
            "dict; build a new dict for your results instead");
  EXPECT_EQ(error_of(src, "task_converter", "missing", measurements(0.1)),
            "step \"task_converter\", line 9, column 12: expected a key of the dict (\"measured_ee_pose\", "
            "\"measured_ee_twist\", \"measured_joint_states\", \"task_u\"), found \"measured_ee_pos\"; did you mean "
            "\"measured_ee_pose\"?");
  EXPECT_EQ(error_of(src, "task_converter", "matmul", measurements(0.1)),
            "step \"task_converter\", line 11, column 12: expected operands of \"@\" with matching inner sizes "
            "((3, 3) @ (6,)), found 3 columns against 6 rows");
  EXPECT_EQ(error_of(src, "task_converter", "truth", measurements(0.1)),
            "step \"task_converter\", line 13, column 8: expected a single truth value, found a vector of shape "
            "(6,); use np.all(...) or np.any(...) for arrays");
}

TEST(Lang, BoundedCost) {
  const char* loop = R"(def f(x):
    s = 0
    for i in range(1000):
        for j in range(1000):
            s = s + i * j
    return s
)";
  EXPECT_EQ(error_of(loop, "task_converter", "f", Value::number(1)),
            "step \"task_converter\", line 5, column 25: expected an evaluation within 1000000 steps, found a "
            "longer computation here; keep loop bounds and array sizes small; converters must be cheap");
  EXPECT_EQ(error_of("def f(x):\n    return f(x)\n", "task_converter", "f", Value::number(1)),
            "step \"task_converter\", line 2, column 12: expected calls nested at most 16 deep, found a deeper "
            "chain of calls; recursion must be bounded; write a for loop instead");
  EXPECT_EQ(error_of("import numpy as np\nx = np.zeros((2000, 2000))\n"),
            "step \"task_converter\", line 2, column 5: expected np.zeros result with at most 1000000 elements, "
            "found 4000000 elements");
  // Heavy array work is charged before it runs: a 1000 x 1000 product needs 1e9 / 64 steps.
  EXPECT_EQ(error_of("import numpy as np\ndef f(x):\n    A = np.ones((1000, 1000))\n    return A @ A\n",
                     "task_converter", "f", Value::number(1)),
            "step \"task_converter\", line 4, column 12: expected an evaluation within 1000000 steps, found a "
            "longer computation here; keep loop bounds and array sizes small; converters must be cheap");
  // Under the limit, the same loop shape finishes.
  const char* small = "def f(x):\n    s = 0\n    for i in range(100):\n        s = s + i\n    return s\n";
  const Program p = compile(small, "s", registry());
  EXPECT_DOUBLE_EQ(call(p, run(p, {}), "f", {Value::number(0)}).as_number(), 4950.0);
}

}  // namespace
}  // namespace mcv::lang
