// `mcverify riccati` end to end: the real executable on JSON case files; exit codes, output fields, messages.

#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>

#include "core/io.h"
#include "tests/cli/cli_runner.h"

namespace {

using mcv::Json;
using mcv::cli_test::CliRun;
using mcv::cli_test::run;
using mcv::cli_test::temp_dir;
using mcv::cli_test::write_case;

// Relative residual accepted for the badly scaled cases (measured: 2e-21 for +1e5, 9e-13 for -1e5 after one Newton
// step): X spans 1e-5 to 1e5 there, so the terms of the residual cancel over ten orders; 1e-10 leaves two orders
// above the measured value and is still four below the solver's own acceptance (1e-6).
constexpr double kScaledResidualTol = 1e-10;

TEST(CliRiccati, CartPoleExampleSolves) {
  const CliRun r = run("riccati --input tasks/examples/cartpole_care.json --repeat 5");
  ASSERT_EQ(r.code, 0) << r.err;
  const Json j = Json::parse(r.out);
  EXPECT_EQ(j["status"], "solved");
  EXPECT_LE(j["residual_rel"].get<double>(), 1e-12);
  EXPECT_GT(j["seconds"].get<double>(), 0.0);
  EXPECT_EQ(j["repeat"], 5);
  ASSERT_EQ(j["K"].size(), 1u);
  ASSERT_EQ(j["K"][0].size(), 4u);
  ASSERT_EQ(j["X"].size(), 4u);
  ASSERT_EQ(j["closed_loop_eigenvalues"].size(), 4u);
  for (const auto& ev : j["closed_loop_eigenvalues"]) EXPECT_LT(ev[0].get<double>(), 0.0);
  EXPECT_GT(j["rcond"].get<double>(), 0.0);
}

TEST(CliRiccati, DareWithSingularRAndOutputFile) {
  const std::string in = write_case("darex3.json", R"({"kind": "dare", "A": [[2, -1], [1, 0]], "B": [[1], [0]],
      "Q": [[0, 0], [0, 1]], "R": [[0]], "S": null})");
  const std::string out = (temp_dir() / "darex3.out.json").string();
  const CliRun r = run("riccati --input " + in + " --output " + out);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(r.out.empty());
  const Json j = mcv::read_json_file(out);
  EXPECT_EQ(j["status"], "solved");
  EXPECT_NEAR(j["X"][0][0].get<double>(), 1.0, 1e-12);
  EXPECT_NEAR(j["X"][1][1].get<double>(), 1.0, 1e-12);
}

// Issue 14: {A = [0 1; 0 +-1e5], B = [0; 1], Q = I, R = 1} is controllable; the former PBH diagnosis, relative
// to ||[A B]||, called it "not stabilizable" (exit 3). Now solved, with a stabilizing gain, in both signs.
TEST(CliRiccati, BadlyScaledControllablePairsSolve) {
  for (const char* a : {"1e5", "-1e5"}) {
    const std::string in = write_case(std::string("scaled") + a + ".json",
                                      std::string(R"({"kind": "care", "A": [[0, 1], [0, )") + a +
                                          R"(]], "B": [[0], [1]], "Q": [[1, 0], [0, 1]], "R": [[1]]})");
    const CliRun r = run("riccati --input " + in);
    ASSERT_EQ(r.code, 0) << a << ": " << r.out << r.err;
    const Json j = Json::parse(r.out);
    EXPECT_EQ(j["status"], "solved") << a;
    EXPECT_LE(j["residual_rel"].get<double>(), kScaledResidualTol) << a;
    for (const auto& ev : j["closed_loop_eigenvalues"]) EXPECT_LT(ev[0].get<double>(), 0.0) << a;
  }
}

// The same spread with the unstable mode out of reach of the input: refused, naming that mode.
TEST(CliRiccati, BadlyScaledUncontrollableUnstableModeRefused) {
  const std::string in = write_case("scaled_unstab.json", R"({"kind": "care", "A": [[1e5, 0], [0, -1]],
      "B": [[0], [1e-3]], "Q": [[1, 0], [0, 1]], "R": [[1]]})");
  const CliRun r = run("riccati --input " + in);
  EXPECT_EQ(r.code, 3) << r.out << r.err;
  const Json j = Json::parse(r.out);
  EXPECT_EQ(j["status"], "no_stabilizing_solution");
  EXPECT_EQ(j["message"], "not stabilizable: (A, B) has the uncontrollable eigenvalue 100000 with Re >= 0");
}

TEST(CliRiccati, NoStabilizingSolutionExits3WithReport) {
  const std::string in = write_case("unstab.json", R"({"kind": "care", "A": [[1, 0], [0, -1]], "B": [[0], [1]],
      "Q": [[1, 0], [0, 1]], "R": [[1]]})");
  const CliRun r = run("riccati --input " + in);
  EXPECT_EQ(r.code, 3);
  const Json j = Json::parse(r.out);
  EXPECT_EQ(j["status"], "no_stabilizing_solution");
  EXPECT_EQ(j["message"], "not stabilizable: (A, B) has the uncontrollable eigenvalue 1 with Re >= 0");
}

TEST(CliRiccati, BadInputNamesFileAndField) {
  const std::string in = write_case("badr.json", R"({"kind": "care", "A": [[0]], "B": [[1]], "Q": [[1]],
      "R": [[-2]]})");
  CliRun r = run("riccati --input " + in);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find(in + ": field \"R\": not positive definite (smallest eigenvalue -2)"), std::string::npos)
      << r.err;

  const std::string shape = write_case("shape.json", R"({"kind": "dare", "A": [[0, 1], [0, 0]], "B": [[1]],
      "Q": [[1, 0], [0, 1]], "R": [[1]]})");
  r = run("riccati --input " + shape);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find(shape + ": field \"B\": expected 2 rows"), std::string::npos) << r.err;

  const std::string kind = write_case("kind.json", R"({"kind": "lyap", "A": [[0]], "B": [[1]], "Q": [[1]],
      "R": [[1]]})");
  r = run("riccati --input " + kind);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find(kind + ": field \"kind\": expected \"care\" or \"dare\""), std::string::npos) << r.err;

  const std::string nan = write_case("nan.json", R"({"kind": "care", "A": [["x"]], "B": [[1]], "Q": [[1]],
      "R": [[1]]})");
  r = run("riccati --input " + nan);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find(nan + ": field \"A\": entry [0][0] is string"), std::string::npos) << r.err;

  const std::string broken = write_case("broken.json", "{\"kind\": \"care\",\n \"A\": [[1]");
  r = run("riccati --input " + broken);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find(broken + ": line 2"), std::string::npos) << r.err;

  r = run("riccati --input " + (temp_dir() / "missing.json").string());
  EXPECT_EQ(r.code, 2);
}

TEST(CliRiccati, HelpDocumentsFormatAndExitCodes) {
  const CliRun r = run("riccati --help");
  EXPECT_EQ(r.code, 0);
  for (const char* s : {"--input", "--output", "--repeat", "\"kind\": \"care\" | \"dare\"", "Exit codes", "2 bad input",
                        "closed_loop_eigenvalues"})
    EXPECT_NE(r.out.find(s), std::string::npos) << s;
}

}  // namespace
