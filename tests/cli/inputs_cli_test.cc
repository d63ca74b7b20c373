// Bad input at the command line, as a new user meets it: every mistake exits 2 with a message that names the
// subcommand, option, file, field or line and the closest known name; nothing is an "internal error".

#include <gtest/gtest.h>

#include <string>

#include "core/io.h"
#include "tests/cli/cli_runner.h"

namespace {

using mcv::cli_test::CliRun;
using mcv::cli_test::run;
using mcv::cli_test::write_case;

void expect_bad_input(const CliRun& r, const std::string& fragment) {
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find(fragment), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find("internal error"), std::string::npos) << r.err;
}

TEST(CliInputs, UnknownSubcommandNamesTheClosestOne) {
  expect_bad_input(run("verfy --task tasks/balance.yaml"),
                   "mcverify: error: unknown subcommand \"verfy\"; did you mean \"verify\"? (subcommands: bench, check,");
  expect_bad_input(run("frobnicate"), "mcverify: error: unknown subcommand \"frobnicate\" (subcommands: bench, check,");
}

TEST(CliInputs, MisspelledOptionNamesTheClosestOne) {
  // CLI11 alone would report the missing --input first.
  expect_bad_input(run("riccati --inptu tasks/examples/cartpole_care.json"),
                   "mcverify riccati: error: unknown option \"--inptu\"; did you mean \"--input\"? (options: ");
  expect_bad_input(run("invariance --spec tasks/examples/nonlinear3.spec.json --thread 2"),
                   "unknown option \"--thread\"; did you mean \"--threads\"?");
  expect_bad_input(run("robot kinova_gen3 --jsno"), "unknown option \"--jsno\"; did you mean \"--json\"?");
  expect_bad_input(run("--verison"), "unknown option \"--verison\"; did you mean \"--version\"?");
  // Values that start with a dash are values, not options.
  const CliRun r = run("robot kinova_gen3 --q -0.1,0.2,0,1,0,1,0 --json");
  EXPECT_EQ(r.code, 0) << r.err;
}

TEST(CliInputs, RobotConfigurationOutsideTheJointLimits) {
  // Actuator2 of the Gen3 is limited to about +-2.41 rad; Actuator1 is continuous (no limit).
  expect_bad_input(run("robot kinova_gen3 --q 0,3.0,0,0,0,0,0"),
                   "--q: value 2 (Actuator2 = 3 rad) is outside the joint's limits [-2.41");
  EXPECT_EQ(run("robot kinova_gen3 --q 10,0,0,0,0,0,0").code, 0);
  expect_bad_input(run("robot franka_panda --q 0,0,0,0,0,0,0"),  // the Panda's fourth joint must be negative
                   "--q: value 4 (Actuator4 = 0 rad) is outside the joint's limits [-3.0718, -0.0698] rad");
}

TEST(CliInputs, OverflowingNumbersAreBadInput) {
  const std::string big = write_case("big.json", "{\"kind\": \"care\", \"A\": [[0, 1], [1e400, 0]],\n"
                                                 " \"B\": [[0], [1]], \"Q\": [[1, 0], [0, 1]], \"R\": [[1]]}");
  expect_bad_input(run("riccati --input " + big),
                   big + ": line 1, column 33: field \"A[1][0]\": number 1e400 is out of the range of a double");
  const std::string typo = write_case("typo.json", R"({"kind": "care", "A": [[0]], "B": [[1]], "Q": [[1]],
      "R": [[1]], "descripton": "x"})");
  expect_bad_input(run("riccati --input " + typo),
                   typo + ": unknown field \"descripton\"; did you mean \"description\"? (expected description, kind,");

  const mcv::Json base = mcv::read_json_file("tasks/examples/nonlinear3.spec.json");
  mcv::Json spec = base;
  spec["samples"] = 1000000000000LL;
  const std::string many = write_case("many.spec.json", spec.dump());
  expect_bad_input(run("invariance --spec " + many),
                   many + ": field \"samples\": 1000000000000, expected an integer from 1 to 1000000");
  spec = base;
  spec["confidence"] = 0.01;
  const std::string low = write_case("low.spec.json", spec.dump());
  expect_bad_input(run("invariance --spec " + low), "0.01 is not a confidence above 0.5");
}

TEST(CliInputs, TaskFileTyposAreBadInput) {
  const std::string task = mcv::read_text_file("tasks/balance.yaml");
  auto with = [&](const std::string& from, const std::string& to) {
    std::string t = task;
    const auto at = t.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    return write_case("typo.yaml", t.replace(at, from.size(), to));
  };
  const std::string design = "tests/synth/data/balance_design.py";
  expect_bad_input(run("verify --design " + design + " --task " + with("duration: 10", "duraton: 3")),
                   "field \"duraton\" (line 20): unknown key; did you mean \"duration\"?");
  expect_bad_input(run("verify --design " + design + " --task " + with("pole_mass: 0.01", "pole_mas: 0.5")),
                   "field \"scene.cart_pole.pole_mas\" (line 13): unknown key; did you mean \"pole_mass\"?");
  expect_bad_input(run("verify --design " + design + " --task " +
                       with("task_success: {samples: 20, confidence: 0.99}", "task_success: {samples: 20, confidnce: 0.99}")),
                   "field \"obligations.task_success.confidnce\"");
  expect_bad_input(run("verify --design " + design + " --task " +
                       with("task_success: {samples: 20,", "task_success: {samples: 3000000000,")),
                   "expected a positive integer of at most 1000000");
}

}  // namespace
