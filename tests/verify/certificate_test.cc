#include "verify/certificate.h"

#include <gtest/gtest.h>

#include <cstdio>

#include "core/error.h"
#include "core/hash.h"
#include "core/version.h"
#include "verify/riccati.h"

namespace mcv::verify {
namespace {

const char* kDesign = "task_model = LinearModel(A, B)\ntask_controller = LQR(Q, R)\n";
const char* kTask = "name: balance\nrobot: kinova_gen3\n";

Json sample_certificate() {
  Eigen::MatrixXd A(2, 2), B(2, 1), Q = Eigen::MatrixXd::Identity(2, 2), R(1, 1);
  A << 0, 1, 9.81, -0.1;
  B << 0, 1;
  R << 0.1;
  const RiccatiResult res = solve_care(A, B, Q, R);
  std::vector<Obligation> obs;
  obs.push_back(check_riccati(RiccatiKind::kContinuous, A, B, Q, R, Eigen::MatrixXd(), res));
  obs.push_back(check_model_stability(RiccatiKind::kContinuous, A, B, res.K, 0.1));
  return make_certificate(kDesign, kTask, "builtin", std::move(obs)).to_json();
}

bool mentions(const CertificateCheck& c, const std::string& text) {
  for (const auto& m : c.mismatches)
    if (m.find(text) != std::string::npos) return true;
  return false;
}

TEST(Certificate, LayoutAndHashes) {
  const Json c = sample_certificate();
  EXPECT_EQ(c["version"], kVersion);
  EXPECT_EQ(c["design_sha256"], sha256_hex(kDesign));  // already canonical
  EXPECT_EQ(c["task_sha256"], sha256_hex(kTask));
  EXPECT_EQ(c["status"], "certified");
  ASSERT_EQ(c["obligations"].size(), 2u);
  for (const Json& o : c["obligations"])
    for (const char* key : {"name", "status", "evidence", "settings", "seconds"}) EXPECT_TRUE(o.contains(key)) << key;
  EXPECT_EQ(c["created"].get<std::string>().size(), 20u);  // 2026-01-01T00:00:00Z
}

TEST(Certificate, WrittenAtomicallyAndReadBackUnchanged) {
  Eigen::MatrixXd A(1, 1), B(1, 1), K(1, 1);
  A << 1;
  B << 1;
  K << 3;
  const Certificate c = make_certificate(kDesign, kTask, "builtin",
                                         {check_model_stability(RiccatiKind::kContinuous, A, B, K)});
  const std::string path = ::testing::TempDir() + "/mcv_certificate_test.json";
  write_certificate(path, c);
  const Json back = read_json_file(path);
  EXPECT_EQ(back, c.to_json());
  EXPECT_TRUE(check_certificate(back, path, std::string(kDesign), std::string(kTask)).ok());
  std::remove(path.c_str());
}

TEST(Certificate, CanonicalTextIgnoresLineEndingsAndTrailingBlanks) {
  EXPECT_EQ(canonical_text("a  \r\nb\t\r\n\n\n"), "a\nb\n");
  EXPECT_EQ(canonical_text("a\rb"), "a\nb\n");
  EXPECT_EQ(canonical_text(""), "");
  EXPECT_EQ(canonical_sha256("x = 1\n"), canonical_sha256("x = 1   \r\n\r\n"));
}

TEST(Certificate, UntouchedCertificateChecks) {
  const CertificateCheck r = check_certificate(sample_certificate(), "cert.json", std::string(kDesign), std::string(kTask));
  EXPECT_TRUE(r.ok()) << (r.mismatches.empty() ? "" : r.mismatches.front());
  EXPECT_GE(r.verified.size(), 6u);
}

// An obligation a time budget cut off carries no evidence: the checker reads it as claiming nothing (seen in the
// repair tests: the stubborn slow converter's certificate made the gate throw), and a certified one without
// evidence is a mismatch.
TEST(Certificate, ObligationWithoutEvidenceClaimsNothingUnlessCertified) {
  Json cert = sample_certificate();
  cert["obligations"][1]["status"] = "inconclusive";
  cert["obligations"][1]["evidence"] = Json::object();
  cert["status"] = "inconclusive";
  const CertificateCheck r = check_certificate(cert, "cert.json", std::string(kDesign), std::string(kTask));
  EXPECT_TRUE(r.ok()) << (r.mismatches.empty() ? "" : r.mismatches.front());
  cert["obligations"][1]["status"] = "certified";
  cert["status"] = "certified";
  const CertificateCheck forged = check_certificate(cert, "cert.json", std::string(kDesign), std::string(kTask));
  EXPECT_TRUE(mentions(forged, "obligation model_stability: certified but the evidence is empty"));
}

TEST(Certificate, AlteredSolutionIsCaughtByTheRecomputedResidual) {
  Json c = sample_certificate();
  Json& X = c["obligations"][0]["evidence"]["X"];
  X[0][0] = X[0][0].get<double>() * 1.01;
  const CertificateCheck r = check_certificate(c, "cert.json");
  ASSERT_FALSE(r.ok());
  EXPECT_TRUE(mentions(r, "obligation riccati: stored residual_rel")) << r.mismatches.front();
  EXPECT_TRUE(mentions(r, "but recomputed"));
}

TEST(Certificate, AlteredMatrixGainEigenvalueStatusOrHashIsCaught) {
  {
    Json c = sample_certificate();
    c["obligations"][1]["evidence"]["A"][1][0] = -9.81;  // model_stability evidence: eigenvalues no longer match
    EXPECT_TRUE(mentions(check_certificate(c, "c"), "obligation model_stability: stored eigenvalues differ"));
  }
  {
    Json c = sample_certificate();
    c["obligations"][0]["evidence"]["K"][0][0] = c["obligations"][0]["evidence"]["K"][0][0].get<double>() + 1e-3;
    EXPECT_TRUE(mentions(check_certificate(c, "c"), "stored K differs"));
  }
  {
    Json c = sample_certificate();
    Json& X = c["obligations"][0]["evidence"]["X"];
    X[0][1] = X[0][1].get<double>() * 1.05;  // breaks symmetry (and the residual)
    EXPECT_TRUE(mentions(check_certificate(c, "c"), "certified but X is not symmetric"));
  }
  {
    Json c = sample_certificate();
    c["obligations"][0]["evidence"]["closed_loop_eigenvalues"][0][0] = 5.0;
    EXPECT_TRUE(mentions(check_certificate(c, "c"), "closed-loop eigenvalues differ"));
  }
  {
    Json c = sample_certificate();
    c["obligations"][1]["status"] = "refuted";
    const CertificateCheck r = check_certificate(c, "c");
    EXPECT_TRUE(mentions(r, "status: stored certified but the obligations give refuted"));
    EXPECT_TRUE(mentions(r, "status refuted but the recomputed stability margin"));
  }
  {
    const CertificateCheck r = check_certificate(sample_certificate(), "c", std::string("x = 2\n"), std::nullopt);
    EXPECT_TRUE(mentions(r, "design_sha256: stored"));
  }
}

TEST(Certificate, MalformedCertificatesThrowNamingTheField) {
  Json c = sample_certificate();
  c.erase("task_sha256");
  try {
    check_certificate(c, "cert.json");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("cert.json: missing field \"task_sha256\""), std::string::npos) << e.what();
  }
  c = sample_certificate();
  c["obligations"][0]["status"] = "maybe";
  EXPECT_THROW(check_certificate(c, "cert.json"), InputError);
  c = sample_certificate();
  c["obligations"][0]["evidence"]["X"] = "not a matrix";
  try {
    check_certificate(c, "cert.json");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("obligations[0].evidence.X"), std::string::npos) << e.what();
  }
  EXPECT_THROW(check_certificate(Json::array(), "cert.json"), InputError);
}

TEST(Certificate, SampledClaimsMustCarryAConsistentBound) {
  Json c = sample_certificate();
  Obligation o;
  o.name = "safety_invariance";
  o.status = ObligationStatus::kCertified;
  o.evidence["statistics"] = make_statistics(300, 300, 7, 1e-6).to_json();
  c["obligations"].push_back(o.to_json());
  EXPECT_TRUE(check_certificate(c, "c").ok());
  c["obligations"][2]["evidence"]["statistics"]["epsilon"] = 1e-9;
  EXPECT_TRUE(mentions(check_certificate(c, "c"), "stored epsilon does not equal"));
  c["obligations"][2]["evidence"]["statistics"]["passed"] = 299;
  EXPECT_TRUE(mentions(check_certificate(c, "c"), "certified but only 299 of 300"));
}

}  // namespace
}  // namespace mcv::verify
