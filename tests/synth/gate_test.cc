// The gate's checker (synth::check_design_certificate) against forged certificates (issue 9): every kind of
// forgery is refused naming what failed, and the genuine certificate passes. Real Simbody plant, real CVODE, the
// builtin designer's balance design (tests/synth/data/balance_design.py, as synthesize writes it) on
// tests/synth/data/balance_quick.yaml (small sample counts: the checks are the same).

#include <gtest/gtest.h>

#include <string>

#include "core/io.h"
#include "exec/task_spec.h"
#include "synth/certify.h"
#include "synth/design.h"
#include "synth/design_compiler.h"
#include "verify/certificate.h"

#include "test_util.h"

namespace mcv::synth {
namespace {

constexpr const char* kTask = testing::kQuickTask;
constexpr const char* kDesign = "tests/synth/data/balance_design.py";

const exec::TaskSpec& task() { return testing::quick_task(); }
const std::string& task_text() { return testing::quick_task_text(); }
const std::string& design_text() {
  static const std::string t = verify::canonical_text(read_text_file(kDesign));
  return t;
}

// The certificate the producer writes for `text` (fresh certificate samples).
Json certificate_for(const std::string& text) {
  const CompileContext ctx = make_compile_context(task());
  const CompiledDesign d = compile_design(Design::from_canonical_text(text, "design"), ctx);
  CertifyOptions o;
  o.threads = 2;
  const CertificationOutcome out = certify_design(d, task(), ctx, o);
  return verify::make_certificate(text, task_text(), "test", out.obligations).to_json();
}

const Json& genuine() {
  static const Json c = certificate_for(design_text());
  return c;
}

GateReport gate(const Json& cert, const std::string& text) {
  GateOptions g;
  g.audit.seed = 7;
  g.audit.threads = 2;
  return check_design_certificate(cert, "certificate.json", text, task(), task_text(), g);
}

Json& obligation(Json& cert, const std::string& name) {
  for (Json& o : cert["obligations"])
    if (o["name"] == name) return o;
  throw std::runtime_error("no obligation " + name);
}

std::string all(const GateReport& r) {
  std::string s;
  for (const std::string& m : r.check.mismatches) s += m + "\n";
  return s;
}

void expect_refused(const GateReport& r, const std::string& what) {
  EXPECT_FALSE(r.ok());
  EXPECT_FALSE(r.compiled.has_value()) << "a refused design must not be handed to the executor";
  EXPECT_NE(all(r).find(what), std::string::npos) << "expected a mismatch naming \"" << what << "\", got:\n" << all(r);
}

TEST(Gate, GenuineCertificateIsCertifiedAndPasses) {
  ASSERT_EQ(genuine()["status"], "certified") << genuine().dump(1).substr(0, 4000);
  const GateReport r = gate(genuine(), design_text());
  EXPECT_TRUE(r.ok()) << all(r);
  ASSERT_TRUE(r.compiled.has_value());
  // Every obligation the templates and the task bring was re-derived or audited.
  for (const char* name : {"interface", "riccati", "model_stability", "plant_stability", "model_fidelity",
                           "task_convergence", "task_success", "actuator_limits"}) {
    bool seen = false;
    for (const std::string& v : r.check.verified) seen = seen || v.rfind(std::string(name) + ":", 0) == 0;
    EXPECT_TRUE(seen) << name;
  }
}

TEST(Gate, AlteredDesignUnderRehashedEvidenceIsRefused) {
  std::string text = design_text();
  const std::string from = "w[4] = task_u[0]";
  ASSERT_NE(text.find(from), std::string::npos);
  text.replace(text.find(from), from.size(), "w[4] = -task_u[0]");
  Json cert = genuine();
  cert["design_sha256"] = verify::canonical_sha256(text);
  const GateReport r = gate(cert, text);
  // The evidence was derived for the other design: the checker's own recomputation disagrees.
  expect_refused(r, "plant_stability");
}

TEST(Gate, MissingObligationsAreRefused) {
  Json cert = genuine();
  Json kept = Json::array();
  for (const Json& o : cert["obligations"])
    if (o["name"] == "interface") kept.push_back(o);
  cert["obligations"] = kept;
  const GateReport r = gate(cert, design_text());
  expect_refused(r, "riccati: required by the design's templates or the task, missing from the certificate");
  expect_refused(r, "task_success: required");
}

TEST(Gate, ThinnedSamplesWithRecomputedEpsilonAreRefused) {
  Json cert = genuine();
  Json& o = obligation(cert, "task_convergence");
  o["settings"]["samples"] = 1;
  o["evidence"]["statistics"]["samples"] = 1;
  o["evidence"]["statistics"]["passed"] = 1;
  o["evidence"]["statistics"]["epsilon"] = std::log(1.0 / o["settings"]["beta"].get<double>());
  o["evidence"]["outcomes"]["passed"] = Json::array({true});
  o["evidence"]["outcomes"]["values"] = Json::array({o["evidence"]["outcomes"]["values"][0]});
  const GateReport r = gate(cert, design_text());
  expect_refused(r, "task_convergence: 1 samples, the task requires at least");
}

TEST(Gate, LoweredConfidenceIsRefused) {
  Json cert = genuine();
  Json& o = obligation(cert, "task_success");
  o["settings"]["beta"] = 0.5;
  const GateReport r = gate(cert, design_text());
  expect_refused(r, "task_success: confidence 0.5, the task requires at least");
}

TEST(Gate, ToleranceWidenedInTheSettingsOrPlacedInTheEvidenceIsRefused) {
  Json cert = genuine();
  obligation(cert, "model_fidelity")["settings"]["tolerance"] = 10.0;
  obligation(cert, "riccati")["evidence"]["residual_tol"] = 1.0;
  const GateReport r = gate(cert, design_text());
  expect_refused(r, "model_fidelity.settings.tolerance");
  expect_refused(r, "\"residual_tol\" is not part of the recomputed evidence");
}

TEST(Gate, LengthenedTrackingTransientIsRefused) {
  // A producer that starts model_fidelity's comparison later than the tracking controller's settling time would
  // skip the part of the response where a wrong model shows first; the checker derives ts from the design.
  Json cert = genuine();
  Json& s = obligation(cert, "model_fidelity")["settings"];
  ASSERT_GT(s.at("transient_seconds").get<double>(), 0.0) << s.dump(1);  // PoseForceController: model-exact
  s["transient_seconds"] = 2.0;
  const GateReport r = gate(cert, design_text());
  expect_refused(r, "model_fidelity.settings.transient_seconds");
}

TEST(Gate, WrongRiccatiSolutionWithConsistentHashesIsRefused) {
  Json cert = genuine();
  Json& x = obligation(cert, "riccati")["evidence"]["X"];
  x[0][0] = x[0][0].get<double>() * 1.01;
  const GateReport r = gate(cert, design_text());
  expect_refused(r, "riccati.evidence.X[0][0]");  // re-derived from the design's own LQR
}

TEST(Gate, UnstableEigenvalueDeclaredNeutralIsRefused) {
  Json cert = genuine();
  Json& ev = obligation(cert, "plant_stability")["evidence"];
  ASSERT_TRUE(ev.contains("transversal_spectral_radius")) << ev.dump(1).substr(0, 2000);
  ev["transversal_spectral_radius"] = 0.5;  // the stored claim no longer matches the plant's one-period map
  const GateReport r = gate(cert, design_text());
  expect_refused(r, "stored transversal spectral radius 0.5 differs from the recomputed");     // internal check
  expect_refused(r, "plant_stability.evidence.transversal_spectral_radius: stored 0.5");  // re-derived
}

TEST(Gate, DialogueSeedInsteadOfTheCertificateSeedIsRefused) {
  Json cert = genuine();
  obligation(cert, "model_fidelity")["settings"]["seed"] = 1;
  const GateReport r = gate(cert, design_text());
  expect_refused(r, "is not the certificate seed");
}

TEST(Gate, AlteredSampleValuesAreCaughtByTheAudit) {
  Json cert = genuine();
  for (Json& v : obligation(cert, "task_success")["evidence"]["outcomes"]["values"]) v = v.get<double>() * 0.5;
  const GateReport r = gate(cert, design_text());
  expect_refused(r, "task_success: audit: sample");
}

// The run from the task's initial state (the one the gated run repeats) is always re-simulated by the checker.
TEST(Gate, InitialStateRunMissingOrAlteredIsRefused) {
  Json cert = genuine();
  ASSERT_EQ(obligation(cert, "task_success")["evidence"]["initial_state_run"]["passed"], true);
  obligation(cert, "task_success")["evidence"].erase("initial_state_run");
  expect_refused(gate(cert, design_text()), "evidence.initial_state_run must record a passing run");
  cert = genuine();
  Json& value = obligation(cert, "task_success")["evidence"]["initial_state_run"]["value"];
  value = value.get<double>() * 0.5;
  expect_refused(gate(cert, design_text()), "the run from the task's initial state re-simulated passes");
}

TEST(Gate, RefutedObligationKeepsTheGateClosed) {
  Json cert = genuine();
  obligation(cert, "task_success")["status"] = "refuted";
  cert["status"] = "refuted";
  const GateReport r = gate(cert, design_text());
  expect_refused(r, "not \"certified\"");
}

TEST(TaskSuccess, StableAboutTheWrongTargetIsRefutedBeforeExecution) {
  std::string text = design_text();
  const std::string from = "    return controller_parameters[\"initial_ee_pose\"]\n";
  ASSERT_NE(text.find(from), std::string::npos);
  text.replace(text.find(from), from.size(),
               "    return controller_parameters[\"initial_ee_pose\"] + np.array([0, 0, 0, 0.03, 0, 0])\n");
  const CompileContext ctx = make_compile_context(task());
  const CompiledDesign d = compile_design(Design::from_canonical_text(text, "design"), ctx);
  CertifyOptions o;
  o.threads = 2;
  const CertificationOutcome out = certify_design(d, task(), ctx, o);
  EXPECT_EQ(out.status(), verify::ObligationStatus::kRefuted);
  for (const verify::Obligation& ob : out.obligations) {
    if (ob.name == "plant_stability") {
      EXPECT_EQ(ob.status, verify::ObligationStatus::kCertified) << ob.message;
    }
    if (ob.name != "task_success") continue;
    EXPECT_EQ(ob.status, verify::ObligationStatus::kRefuted);
    ASSERT_TRUE(ob.counterexample.has_value());
    EXPECT_NE(ob.counterexample->what.find("ee_x"), std::string::npos) << ob.counterexample->what;
  }
}

}  // namespace
}  // namespace mcv::synth
