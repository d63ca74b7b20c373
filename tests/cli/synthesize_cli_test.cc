// `mcverify synthesize` as a user runs it: files written into --out, exit codes, the certificate checks with
// `mcverify check`, a replay of the transcript, and bad input named in the error.

#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "cli_runner.h"
#include "core/io.h"

namespace mcv::cli_test {
namespace {

constexpr const char* kTask = "tests/synth/data/balance_quick.yaml";

TEST(SynthesizeCli, BuiltinDesignerCertifiesRunsAndWritesEveryFile) {
  const std::string out = (temp_dir() / "balance").string();
  const CliRun r = run(std::string("synthesize --task ") + kTask + " --certify --out " + out + " --json");
  ASSERT_EQ(r.code, 0) << r.out << r.err;
  const Json j = Json::parse(r.out);
  EXPECT_EQ(j.at("verdict"), "certified and succeeded");
  EXPECT_TRUE(j.at("gate_open").get<bool>());
  EXPECT_EQ(j.at("designer").get<std::string>().rfind("builtin", 0), 0u);
  for (const char* f : {"design.py", "transcript.jsonl", "certificate.json", "trajectory.csv", "report.md", "report.html"})
    EXPECT_TRUE(std::filesystem::exists(out + "/" + f)) << f;
  // No temporary file is left behind.
  for (const auto& e : std::filesystem::directory_iterator(out))
    EXPECT_EQ(e.path().filename().string().find(".tmp"), std::string::npos) << e.path();
  const std::string html = read_text_file(out + "/report.html");
  EXPECT_NE(html.find("<svg"), std::string::npos);
  EXPECT_EQ(html.find("<script"), std::string::npos);

  // The certificate re-verifies independently against the design and the task it hashes.
  const CliRun check = run("check " + out + "/certificate.json --design " + out + "/design.py --task " + kTask);
  EXPECT_EQ(check.code, 0) << check.out << check.err;

  // Replaying the transcript gives the same design and certificate content.
  const std::string replay_out = (temp_dir() / "replay").string();
  const CliRun again = run(std::string("synthesize --task ") + kTask + " --certify --designer replay:" + out +
                           "/transcript.jsonl --out " + replay_out + " --json");
  ASSERT_EQ(again.code, 0) << again.out << again.err;
  const Json k = Json::parse(again.out);
  EXPECT_EQ(k.at("design_sha256"), j.at("design_sha256"));
  EXPECT_EQ(read_text_file(replay_out + "/design.py"), read_text_file(out + "/design.py"));

  // The gate: `run` executes the design with its certificate, and refuses an altered design.
  const CliRun ran = run("run --design " + out + "/design.py --certificate " + out + "/certificate.json --task " +
                         kTask + " --json");
  EXPECT_EQ(ran.code, 0) << ran.out << ran.err;
  EXPECT_EQ(Json::parse(ran.out).at("status"), "succeeded");
  std::string altered = read_text_file(out + "/design.py");
  const std::size_t at = altered.find("R = np.array([[");
  ASSERT_NE(at, std::string::npos);
  altered.insert(at + 15, "1");  // R = 1 becomes R = 11
  const std::string altered_path = write_case("altered_design.py", altered);
  const CliRun refused =
      run("run --design " + altered_path + " --certificate " + out + "/certificate.json --task " + kTask);
  EXPECT_EQ(refused.code, 1);
  EXPECT_NE(refused.err.find("the gate refused"), std::string::npos) << refused.err;
  EXPECT_NE(refused.err.find("design_sha256"), std::string::npos) << refused.err;

  // `verify` certifies the design file on its own, with the same design hash.
  const CliRun verified = run("verify --design " + out + "/design.py --task " + kTask + " --output " + out +
                              "/reverified.json --json");
  EXPECT_EQ(verified.code, 0) << verified.out << verified.err;
  EXPECT_EQ(read_json_file(out + "/reverified.json").at("design_sha256"), j.at("design_sha256"));
}

TEST(SynthesizeCli, BadInputIsNamedAndExitsTwo) {
  const std::string out = (temp_dir() / "bad").string();
  CliRun r = run(std::string("synthesize --task ") + kTask + " --designer oracle --out " + out);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--designer: expected builtin, llm or replay:FILE"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(out)) << "nothing is written for bad input";
  r = run(std::string("synthesize --task ") + kTask + " --mode oracle --out " + out);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--mode: expected one of api, hierarchy, template, full"), std::string::npos) << r.err;
  r = run("synthesize --task tasks/no_such_task.yaml --certify --out " + out);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("tasks/no_such_task.yaml"), std::string::npos) << r.err;
  r = run(std::string("synthesize --task ") + kTask + " --designer replay:" + out + "/missing.jsonl --out " + out);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("missing.jsonl"), std::string::npos) << r.err;
  r = run(std::string("synthesize --task ") + kTask + " --certify --time-budget -5 --out " + out);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--time-budget"), std::string::npos) << r.err;
  // An LLM designer without a model configured is bad input, not a network attempt.
  r = run(std::string("env -u MCVERIFY_LLM_MODEL ") + MCVERIFY_BIN + " synthesize --task " + kTask +
          " --designer llm --out " + out);
  EXPECT_EQ(r.code, 2) << r.err;
}

TEST(SynthesizeCli, WithoutCertifyNothingExecutesAndTheExitIsOne) {
  const std::string out = (temp_dir() / "nocert").string();
  const CliRun r = run(std::string("synthesize --task ") + kTask + " --out " + out);
  EXPECT_EQ(r.code, 1) << r.out << r.err;
  EXPECT_NE(r.out.find("--certify not given"), std::string::npos) << r.out;
  EXPECT_TRUE(std::filesystem::exists(out + "/design.py"));
  EXPECT_FALSE(std::filesystem::exists(out + "/certificate.json"));
  EXPECT_FALSE(std::filesystem::exists(out + "/trajectory.csv"));
}

// A synthesis always ends (issue 15): a time budget far below what certification needs (the builtin design takes
// tens of seconds here) ends the run inconclusive, exit 3, with nothing executed and the reason in the verdict.
TEST(SynthesizeCli, ATimeBudgetEndsTheRunInconclusiveWithNothingExecuted) {
  const std::string out = (temp_dir() / "budget").string();
  const CliRun r = run(std::string("synthesize --task ") + kTask + " --certify --time-budget 0.5 --out " + out);
  EXPECT_EQ(r.code, 3) << r.out << r.err;
  EXPECT_NE(r.out.find("time budget of 0.5 s ran out"), std::string::npos) << r.out;
  EXPECT_TRUE(std::filesystem::exists(out + "/report.md"));
  EXPECT_FALSE(std::filesystem::exists(out + "/trajectory.csv"));
}

}  // namespace
}  // namespace mcv::cli_test
