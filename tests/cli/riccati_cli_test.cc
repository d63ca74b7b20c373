// `mcverify riccati` end to end: the real executable on JSON case files; exit codes, output fields, messages.

#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>

#include "core/io.h"

namespace {

using mcv::Json;

struct CliRun {
  int code = -1;
  std::string out, err;
};

std::filesystem::path temp_dir() {
  static const std::filesystem::path dir = [] {
    auto d = std::filesystem::temp_directory_path() / ("mcv_cli_riccati_" + std::to_string(::getpid()));
    std::filesystem::create_directories(d);
    return d;
  }();
  return dir;
}

// Removes the scratch folder after the last test.
class ScratchCleanup : public ::testing::Environment {
 public:
  void TearDown() override { std::filesystem::remove_all(temp_dir()); }
};
const auto* const kCleanup = ::testing::AddGlobalTestEnvironment(new ScratchCleanup);

CliRun run(const std::string& args) {
  const auto out = temp_dir() / "stdout.txt", err = temp_dir() / "stderr.txt";
  const std::string cmd = std::string(MCVERIFY_BIN) + " " + args + " >" + out.string() + " 2>" + err.string();
  const int status = std::system(cmd.c_str());
  CliRun r;
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = mcv::read_text_file(out.string());
  r.err = mcv::read_text_file(err.string());
  return r;
}

std::string write_case(const std::string& name, const std::string& text) {
  const auto p = temp_dir() / name;
  mcv::write_file_atomic(p.string(), text);
  return p.string();
}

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
