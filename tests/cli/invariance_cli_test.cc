// `mcverify invariance` on safe sets sampled through a level-set cover (verify/level_set_cover.h), end to end:
// a damped pendulum under LQR with a Lyapunov-ellipse safe set and a half-plane unsafe set given without a
// region (the default region for half-spaces), a safe set of 1e-6 of its region in 4-D, and a provably empty one.
//
// tasks/examples/pendulum_lqr_halfplane.spec.json: theta'' = -9.81 sin(theta) - 0.1 theta' + u, u = -K x with
// K the LQR gain of the linearization at 0 (A = [[0, 1], [-9.81, -0.1]], B = [0; 1], Q = I, R = 1) and
// phi = x' X x - c, X the CARE solution, c = 0.8^2 / (X^-1)_11 so that the ellipse reaches |theta| = 0.8; the
// unsafe set is theta >= 1. The test re-derives K and X with `mcverify riccati`.

#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "core/io.h"
#include "tests/cli/cli_runner.h"

namespace {

using mcv::Json;
using mcv::cli_test::CliRun;
using mcv::cli_test::run;
using mcv::cli_test::write_case;

const std::string kPendulum = "tasks/examples/pendulum_lqr_halfplane.spec.json";
const std::string kSmall4d = "tasks/examples/small_safe_set_4d.spec.json";
constexpr double kRiccatiTol = 1e-12;  // relative: the spec's numbers were printed with 17 digits

const Json& invariance_condition(const Json& report) { return report["conditions"][2]; }

// The pendulum spec's gain and Lyapunov matrix, as written in the spec.
struct PendulumNumbers {
  const char* k0 = "0.05083667849741992";
  const char* k1 = "0.9543592162990931";
  const char* x00 = "9.415864032393895";
  const char* two_x01 = "0.10167335699483984";
  const char* x11 = "0.9543592162990931";
};

TEST(CliInvariance, PendulumGainAndIndexAreTheLqrSolution) {
  const PendulumNumbers p;
  const Json spec = mcv::read_json_file(kPendulum);
  const std::string u = spec["controller"]["u"], phi = spec["safety_index"];
  for (const char* s : {p.k0, p.k1}) EXPECT_NE(u.find(s), std::string::npos) << s;
  for (const char* s : {p.x00, p.two_x01, p.x11}) EXPECT_NE(phi.find(s), std::string::npos) << s;
  const std::string in = write_case("pendulum_care.json", R"({"kind": "care", "A": [[0, 1], [-9.81, -0.1]],
      "B": [[0], [1]], "Q": [[1, 0], [0, 1]], "R": [[1]]})");
  const CliRun r = run("riccati --input " + in);
  ASSERT_EQ(r.code, 0) << r.err;
  const Json j = Json::parse(r.out);
  auto expect_close = [](double got, const char* want) {
    EXPECT_NEAR(got, std::stod(want), kRiccatiTol * std::abs(std::stod(want))) << want;
  };
  expect_close(j["K"][0][0], p.k0);
  expect_close(j["K"][0][1], p.k1);
  expect_close(j["X"][0][0], p.x00);
  expect_close(2.0 * j["X"][0][1].get<double>(), p.two_x01);
  expect_close(j["X"][1][1], p.x11);
}

TEST(CliInvariance, PendulumWithAHalfPlaneAndNoRegionIsCertified) {
  const CliRun r = run("invariance --spec " + kPendulum + " --threads 2");
  ASSERT_EQ(r.code, 0) << r.err << r.out;
  const Json j = Json::parse(r.out);
  EXPECT_EQ(j["status"], "certified");
  // The default region for half-spaces: the initial box [-0.2, 0.2] x [-0.65, 0.65] grown 4 times, joined with
  // the same box centred at (1, 0), the boundary point nearest the initial set's centre.
  EXPECT_NE(j["region"]["rule"].get<std::string>().find("half-spaces"), std::string::npos);
  EXPECT_EQ(j["region"]["set"]["lower"], Json::parse("[-0.8, -2.6]"));
  EXPECT_EQ(j["region"]["set"]["upper"], Json::parse("[1.8, 2.6]"));
  const Json& c = invariance_condition(j);
  EXPECT_EQ(c["status"], "certified") << c["message"];
  EXPECT_EQ(c["sampled_set"], "i.i.d. uniform on {x in region : phi <= 0}");
  EXPECT_EQ(c["samples"], 1000);
  // The spec states "confidence": 0.999999, so beta = 1 - 0.999999 (1e-6 up to its rounding).
  EXPECT_NEAR(c["epsilon"].get<double>(), std::log(1.0 / (1.0 - 0.999999)) / 1000.0, 1e-15);
  EXPECT_GT(c["cover_boxes"].get<int>(), 0);
  EXPECT_GT(c["acceptance_rate"].get<double>(), 0.5);
  EXPECT_EQ(c["boundary_band"]["status"], "certified");
  EXPECT_EQ(c["boundary_band"]["samples"], 500);
  EXPECT_EQ(c["boundary_band"]["sampled_set"], "i.i.d. uniform on {x in region : -0.05 <= phi <= 0}");
  // The half-plane's near side was sampled for "phi > 0 on the unsafe set".
  EXPECT_EQ(j["conditions"][1]["status"], "certified");
  EXPECT_EQ(j["conditions"][1]["evidence"]["set"]["type"], "halfspace");
}

TEST(CliInvariance, SafeSetOfOneMillionthOfTheRegionIsSampledExactly) {
  const CliRun r = run("invariance --spec " + kSmall4d + " --threads 2");
  ASSERT_EQ(r.code, 0) << r.err << r.out;
  const Json j = Json::parse(r.out);
  EXPECT_EQ(j["status"], "certified");
  EXPECT_EQ(j["region"]["rule"], "given: the spec's \"region\"");
  const Json& c = invariance_condition(j);
  EXPECT_EQ(c["status"], "certified") << c["message"];
  EXPECT_LT(c["cover_fraction"].get<double>(), 1e-4);     // the set itself is 1e-6 of the region
  EXPECT_GT(c["acceptance_rate"].get<double>(), 0.05);    // plain rejection: 1e-6
  EXPECT_EQ(c["evidence"]["cover"]["accepted"], 1000);
}

TEST(CliInvariance, ProvablyEmptySafeSetIsAFindingNotAFailure) {
  const std::string spec = write_case("empty_safe_set.spec.json", R"({"states": ["x"], "inputs": [],
      "dynamics": {"x": "-x"}, "safety_index": "x**2 + 1",
      "initial_set": {"type": "box", "lower": [-0.1], "upper": [0.1]},
      "unsafe_set": {"type": "box", "lower": [2], "upper": [3]},
      "horizon": 1, "samples": 20, "beta": 0.01, "seed": 1})");
  const CliRun r = run("invariance --spec " + spec);
  EXPECT_EQ(r.code, 1) << r.err;  // phi <= 0 fails on the initial set
  const Json j = Json::parse(r.out);
  EXPECT_EQ(j["conditions"][0]["status"], "refuted");
  const Json& c = invariance_condition(j);
  EXPECT_EQ(c["provably_empty"], true);
  EXPECT_EQ(c["status"], "certified");
  EXPECT_NE(c["message"].get<std::string>().find("provably empty"), std::string::npos) << c["message"];
}

}  // namespace
