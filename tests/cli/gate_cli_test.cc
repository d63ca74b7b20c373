// The gate as a user meets it: `mcverify verify` writes a certificate, `mcverify run` executes the design only
// when the re-deriving checker accepts it, and a forged certificate is refused with exit 1 and nothing executed
// (no trajectory written). The real executable on the real Simbody plant (tests/synth/data/balance_quick.yaml).

#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "core/io.h"
#include "tests/cli/cli_runner.h"
#include "verify/certificate.h"

namespace {

using mcv::Json;
using mcv::cli_test::CliRun;
using mcv::cli_test::run;
using mcv::cli_test::temp_dir;
using mcv::cli_test::write_case;

constexpr const char* kTask = mcv::cli_test::kQuickTask;
constexpr const char* kDesign = mcv::cli_test::kBalanceDesign;

bool contains(const std::string& s, const std::string& what) { return s.find(what) != std::string::npos; }

const std::string& certificate() { return mcv::cli_test::balance_certificate(); }

TEST(CliGate, GenuineCertificateRunsAndWritesTheTrajectory) {
  const std::string out = (temp_dir() / "genuine").string();
  const CliRun r = run(std::string("run --design ") + kDesign + " --certificate " + certificate() + " --task " + kTask +
                       " --threads 2 --audit-seed 3 --out " + out);
  EXPECT_EQ(r.code, 0) << r.out << r.err;
  EXPECT_TRUE(contains(r.out, "certificate re-derived")) << r.out;
  EXPECT_TRUE(std::filesystem::exists(out + "/trajectory.csv"));
}

TEST(CliGate, AlteredDesignWithRehashedCertificateIsRefusedAndNothingRuns) {
  std::string text = mcv::read_text_file(kDesign);
  const std::string from = "w[4] = task_u[0]";
  ASSERT_TRUE(contains(text, from));
  text.replace(text.find(from), from.size(), "w[4] = -task_u[0]");
  const std::string design = write_case("altered.py", text);
  Json cert = mcv::read_json_file(certificate());
  cert["design_sha256"] = mcv::verify::canonical_sha256(text);
  const std::string forged = write_case("forged.json", cert.dump(1));
  const std::string out = (temp_dir() / "forged").string();
  const CliRun r = run("run --design " + design + " --certificate " + forged + " --task " + kTask +
                       " --threads 2 --out " + out);
  EXPECT_EQ(r.code, 1) << r.out << r.err;
  EXPECT_TRUE(contains(r.err, "the gate refused")) << r.err;
  EXPECT_TRUE(contains(r.err, "nothing was executed")) << r.err;
  EXPECT_FALSE(std::filesystem::exists(out + "/trajectory.csv"));
}

TEST(CliGate, CheckWithoutDesignAndTaskSaysInternalConsistencyOnly) {
  const CliRun r = run("check " + certificate());
  EXPECT_EQ(r.code, 0) << r.out << r.err;
  EXPECT_TRUE(contains(r.out, "internal consistency only")) << r.out;
  const CliRun full = run("check " + certificate() + " --design " + kDesign + " --task " + kTask + " --threads 2");
  EXPECT_EQ(full.code, 0) << full.out << full.err;
  EXPECT_TRUE(contains(full.out, "re-derived from the design and the task")) << full.out;
}

TEST(CliGate, CertificateWithoutTaskSuccessIsRefusedByCheck) {
  Json cert = mcv::read_json_file(certificate());
  Json kept = Json::array();
  for (const Json& o : cert["obligations"])
    if (o["name"] != "task_success") kept.push_back(o);
  cert["obligations"] = kept;
  const std::string forged = write_case("no_success.json", cert.dump(1));
  const CliRun r = run("check " + forged + " --design " + kDesign + " --task " + kTask + " --threads 2");
  EXPECT_EQ(r.code, 1) << r.out << r.err;
  EXPECT_TRUE(contains(r.out, "task_success: required by the design's templates or the task, missing")) << r.out;
}

}  // namespace
