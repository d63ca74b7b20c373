// `mcverify keygen`, `check --trusted-key` and the fail-fast `--sign-key` of verify and synthesize, end to end:
// the real executable, its exit codes and messages.

#include <gtest/gtest.h>
#include <sys/stat.h>

#include <filesystem>
#include <string>

#include "core/io.h"
#include "tests/cli/cli_runner.h"
#include "verify/certificate.h"
#include "verify/obligations.h"
#include "verify/riccati.h"
#include "verify/signature.h"

namespace {

using mcv::Json;
using mcv::cli_test::CliRun;
using mcv::cli_test::run;
using mcv::cli_test::temp_dir;
using mcv::cli_test::write_case;

bool contains(const std::string& s, const std::string& what) { return s.find(what) != std::string::npos; }

std::string scratch(const std::string& name) { return (temp_dir() / name).string(); }

// Runs `mcverify keygen` for "<name>.pem" / "<name>.pub.pem" and returns the key id it prints in --json.
std::string keygen(const std::string& name) {
  const CliRun r = run("keygen --private " + scratch(name + ".pem") + " --public " + scratch(name + ".pub.pem") +
                       " --json");
  EXPECT_EQ(r.code, 0) << r.err;
  return Json::parse(r.out).at("key_id").get<std::string>();
}

// A certificate that passes `check` (a real Riccati obligation), signed with `private_key` unless it is empty.
std::string write_certificate_file(const std::string& name, const std::string& private_key) {
  Eigen::MatrixXd A(2, 2), B(2, 1), Q = Eigen::MatrixXd::Identity(2, 2), R(1, 1);
  A << 0, 1, 0, 0;
  B << 0, 1;
  R << 1;
  const auto res = mcv::verify::solve_care(A, B, Q, R);
  std::vector<mcv::verify::Obligation> obs;
  obs.push_back(mcv::verify::check_riccati(mcv::verify::RiccatiKind::kContinuous, A, B, Q, R, Eigen::MatrixXd(), res));
  Json cert = mcv::verify::make_certificate("design text\n", "task text\n", "test", std::move(obs)).to_json();
  if (!private_key.empty()) mcv::verify::sign_certificate(cert, private_key);
  return write_case(name, cert.dump(2) + "\n");
}

TEST(CliKeygen, WritesAKeyPairAndRefusesToOverwriteWithoutForce) {
  const std::string priv = scratch("cli.pem"), pub = scratch("cli.pub.pem");
  const CliRun first = run("keygen --private " + priv + " --public " + pub);
  ASSERT_EQ(first.code, 0) << first.err;
  EXPECT_TRUE(contains(first.out, mcv::verify::SigningKey::load(priv).key_id())) << first.out;
  struct stat st {};
  ASSERT_EQ(::stat(priv.c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 07777, 0600u);

  const CliRun again = run("keygen --private " + priv + " --public " + pub);
  EXPECT_EQ(again.code, 2);
  EXPECT_TRUE(contains(again.err, priv) && contains(again.err, "exists")) << again.err;
  const CliRun forced = run("keygen --private " + priv + " --public " + pub + " --force");
  EXPECT_EQ(forced.code, 0) << forced.err;

  const CliRun missing = run("keygen --private " + priv);
  EXPECT_EQ(missing.code, 2);
  const CliRun help = run("keygen --help");
  EXPECT_EQ(help.code, 0);
  EXPECT_TRUE(contains(help.out, "--force") && contains(help.out, "Exit codes")) << help.out;
}

TEST(CliCheck, TrustedKeyAcceptsItsOwnSignatureOnly) {
  const std::string alice = keygen("alice");
  const std::string bob = keygen("bob");
  const std::string cert = write_certificate_file("signed.json", scratch("alice.pem"));

  const CliRun any = run("check " + cert);
  EXPECT_EQ(any.code, 0) << any.out << any.err;
  EXPECT_TRUE(contains(any.out, "valid Ed25519 signature by key " + alice)) << any.out;

  const CliRun trusted = run("check " + cert + " --trusted-key " + scratch("alice.pub.pem") + " --json");
  EXPECT_EQ(trusted.code, 0) << trusted.out << trusted.err;
  const Json j = Json::parse(trusted.out);
  EXPECT_EQ(j["ok"], true);
  EXPECT_EQ(j["signature"]["status"], "valid");
  EXPECT_EQ(j["signature"]["key_id"], alice);

  const CliRun other = run("check " + cert + " --trusted-key " + scratch("bob.pub.pem"));
  EXPECT_EQ(other.code, 1) << other.out << other.err;
  EXPECT_TRUE(contains(other.out, "untrusted") && contains(other.out, bob)) << other.out;
}

TEST(CliCheck, AlteredSignedCertificateFailsEvenWithoutATrustedKey) {
  keygen("signer");
  const std::string cert = write_certificate_file("altered.json", scratch("signer.pem"));
  Json j = mcv::read_json_file(cert);
  j["designer"] = "someone else";  // not part of the evidence check: only the signature catches it
  mcv::write_file_atomic(cert, j.dump(2));
  const CliRun r = run("check " + cert + " --json");
  EXPECT_EQ(r.code, 1) << r.out << r.err;
  const Json out = Json::parse(r.out);
  EXPECT_EQ(out["ok"], false);
  ASSERT_EQ(out["mismatches"].size(), 1u);  // the evidence checks; only the signature fails
  EXPECT_EQ(out["mismatches"][0].get<std::string>().rfind("signature: invalid", 0), 0u) << out["mismatches"][0];
  EXPECT_EQ(out["signature"]["status"], "invalid");
}

TEST(CliCheck, UnsignedPassesUnlessATrustedKeyIsRequired) {
  keygen("required");
  const std::string cert = write_certificate_file("unsigned.json", "");
  const CliRun free = run("check " + cert);
  EXPECT_EQ(free.code, 0) << free.out << free.err;
  EXPECT_TRUE(contains(free.out, "unsigned")) << free.out;
  const CliRun required = run("check " + cert + " --trusted-key " + scratch("required.pub.pem"));
  EXPECT_EQ(required.code, 1) << required.out << required.err;
  EXPECT_TRUE(contains(required.out, "required")) << required.out;
}

TEST(CliCheck, BadTrustedKeyFileExit2NamingIt) {
  const std::string cert = write_certificate_file("any.json", "");
  const std::string bad = write_case("not_a_key.pem", "hello\n");
  for (const std::string& key : {bad, scratch("absent.pub.pem")}) {
    const CliRun r = run("check " + cert + " --trusted-key " + key);
    EXPECT_EQ(r.code, 2) << r.out << r.err;
    EXPECT_TRUE(contains(r.err, key)) << r.err;
  }
}

// The key is checked before anything else: the design and task here do not exist, yet the key file is named.
TEST(CliSignKey, BadKeyFailsFastInVerifyAndSynthesize) {
  const std::string bad = write_case("bad_sign.pem", "hello\n");
  const CliRun v = run("verify --design " + scratch("absent.py") + " --task " + scratch("absent.yaml") +
                       " --sign-key " + bad);
  EXPECT_EQ(v.code, 2) << v.err;
  EXPECT_TRUE(contains(v.err, bad)) << v.err;
  const std::string out = scratch("synth_out");
  const CliRun s =
      run("synthesize --certify --task " + scratch("absent.yaml") + " --out " + out + " --sign-key " + bad);
  EXPECT_EQ(s.code, 2) << s.err;
  EXPECT_TRUE(contains(s.err, bad)) << s.err;
  EXPECT_FALSE(std::filesystem::exists(out));  // nothing written
  const CliRun uncertified = run("synthesize --task " + scratch("absent.yaml") + " --sign-key " + bad);
  EXPECT_EQ(uncertified.code, 2);
  EXPECT_TRUE(contains(uncertified.err, "--certify")) << uncertified.err;
}

}  // namespace
