// `mcverify invariance` and `mcverify check` end to end: the real executable, its exit codes and messages.

#include <gtest/gtest.h>

#include <string>

#include "core/io.h"
#include "tests/cli/cli_runner.h"
#include "verify/certificate.h"
#include "verify/obligations.h"
#include "verify/riccati.h"

namespace {

using mcv::Json;
using mcv::cli_test::CliRun;
using mcv::cli_test::run;
using mcv::cli_test::temp_dir;
using mcv::cli_test::write_case;

bool contains(const std::string& s, const std::string& what) { return s.find(what) != std::string::npos; }

TEST(CliInvariance, SafetyFilterIsCertifiedExit0) {
  const CliRun r = run("invariance --spec tasks/examples/double_integrator_safety_filter.spec.json --threads 2");
  ASSERT_EQ(r.code, 0) << r.err;
  const Json j = Json::parse(r.out);
  EXPECT_EQ(j["status"], "certified");
  EXPECT_FALSE(j["conditions"].empty());
}

TEST(CliInvariance, UnfilteredIsRefutedExit1WithCounterexample) {
  const CliRun r = run("invariance --spec tasks/examples/double_integrator_unfiltered.spec.json");
  ASSERT_EQ(r.code, 1) << r.err;
  const Json j = Json::parse(r.out);
  EXPECT_EQ(j["status"], "refuted");
  ASSERT_TRUE(j.contains("counterexample"));
  EXPECT_TRUE(j["counterexample"].contains("initial_state"));
}

TEST(CliInvariance, MalformedSpecExit2NamesTheField) {
  const std::string spec = write_case("bad.spec.json", R"({"states": ["x1"], "inputs": [],
      "dynamics": {"x1": "-x1 + x4"}, "safety_index": "x1**2 - 1",
      "initial_set": {"type": "box", "lower": [-0.1], "upper": [0.1]}, "horizon": 1, "samples": 10})");
  const CliRun r = run("invariance --spec " + spec);
  EXPECT_EQ(r.code, 2);
  EXPECT_TRUE(contains(r.err, "dynamics.x1")) << r.err;
  EXPECT_TRUE(contains(r.err, "x4")) << r.err;
}

// A certificate with a real Riccati obligation, written where the CLI can read it.
std::string write_certificate_file(const std::string& name) {
  Eigen::MatrixXd A(2, 2), B(2, 1), Q = Eigen::MatrixXd::Identity(2, 2), R(1, 1);
  A << 0, 1, 0, 0;
  B << 0, 1;
  R << 1;
  const auto res = mcv::verify::solve_care(A, B, Q, R);
  std::vector<mcv::verify::Obligation> obs;
  obs.push_back(mcv::verify::check_riccati(mcv::verify::RiccatiKind::kContinuous, A, B, Q, R, Eigen::MatrixXd(), res));
  const auto cert = mcv::verify::make_certificate("design text\n", "task text\n", "test", std::move(obs));
  const std::string path = (temp_dir() / name).string();
  mcv::verify::write_certificate(path, cert);
  return path;
}

TEST(CliCheck, IntactCertificateChecksExit0AndSaysItWasInternalOnly) {
  const std::string cert = write_certificate_file("ok.json");
  const CliRun r = run("check " + cert);
  EXPECT_EQ(r.code, 0) << r.out << r.err;
  EXPECT_TRUE(contains(r.out, "internal consistency only")) << r.out;
  // Re-deriving needs both files: one alone is bad input.
  const CliRun half = run("check " + cert + " --design " + write_case("design.py", "design text\n"));
  EXPECT_EQ(half.code, 2) << half.out << half.err;
  EXPECT_TRUE(contains(half.err, "--design and --task go together")) << half.err;
}

TEST(CliCheck, AlteredSolutionExit1NamesTheMismatch) {
  const std::string cert = write_certificate_file("tampered.json");
  Json j = mcv::read_json_file(cert);
  bool altered = false;
  for (auto& ob : j["obligations"]) {
    if (ob["name"] != "riccati") continue;
    ASSERT_TRUE(ob["evidence"].contains("X"));
    ob["evidence"]["X"][0][0] = ob["evidence"]["X"][0][0].get<double>() * 1.01;
    altered = true;
  }
  ASSERT_TRUE(altered);
  mcv::write_file_atomic(cert, j.dump(2));
  const CliRun r = run("check " + cert);
  EXPECT_EQ(r.code, 1) << r.out << r.err;
  EXPECT_TRUE(contains(r.out + r.err, "riccati")) << r.out << r.err;
}

TEST(CliCheck, WrongDesignHashExit1) {
  const std::string cert = write_certificate_file("hash.json");
  const std::string design = write_case("other.py", "another design\n");
  const CliRun r = run("check " + cert + " --design " + design + " --task tests/synth/data/balance_quick.yaml");
  EXPECT_EQ(r.code, 1) << r.out << r.err;
  EXPECT_TRUE(contains(r.out + r.err, "design")) << r.out << r.err;
}

TEST(CliCheck, MalformedCertificateExit2) {
  const std::string cert = write_case("malformed.json", R"({"version": "0.1.0"})");
  const CliRun r = run("check " + cert);
  EXPECT_EQ(r.code, 2) << r.out << r.err;
}

}  // namespace
