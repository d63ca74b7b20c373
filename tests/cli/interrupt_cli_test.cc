// Interruption and output files, as a user meets them: SIGINT / SIGTERM sent to a running `mcverify synthesize`,
// `verify`, `invariance` and `riccati` stop it with exit 130 and leave the output folder with its complete
// previous outputs or none; replay refuses an incomplete transcript and a replay into the recording's own folder;
// `synthesize` without --certify lists only the files it wrote.
//
// The signal is sent once the child has installed its handler (/proc/PID/status) and, for the mid-run case, once
// its first dialogue answer is recorded in its staging folder: both are points before work that polls the flag,
// so exit 130 is deterministic (no sleeps, no timing).

#include <gtest/gtest.h>

#include <csignal>
#include <filesystem>
#include <map>
#include <string>

#include "cli_runner.h"
#include "core/io.h"

namespace mcv::cli_test {
namespace {

namespace fs = std::filesystem;

constexpr const char* kTask = "tests/synth/data/balance_quick.yaml";
constexpr const char* kDesign = "tests/synth/data/balance_design.py";
constexpr int kInterruptedExit = 130;

// Every file under `dir` (hidden ones and sub-folders included), path relative to dir -> content.
std::map<std::string, std::string> snapshot(const fs::path& dir) {
  std::map<std::string, std::string> files;
  if (!fs::exists(dir)) return files;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    files[fs::relative(e.path(), dir).string()] = e.is_regular_file() ? read_text_file(e.path().string()) : "<dir>";
  return files;
}

// A finished, certified synthesis (run once): the previous outputs of the tests below.
const fs::path& recorded() {
  static const fs::path dir = [] {
    const fs::path d = temp_dir() / "recorded";
    const CliRun r = run(std::string("synthesize --task ") + kTask + " --certify --out " + d.string());
    EXPECT_EQ(r.code, 0) << r.out << r.err;
    return d;
  }();
  return dir;
}

fs::path copy_of_recorded(const std::string& name) {
  const fs::path d = temp_dir() / name;
  fs::remove_all(d);
  fs::copy(recorded(), d, fs::copy_options::recursive);
  return d;
}

bool has_lines(const fs::path& file) {
  std::error_code ec;
  return fs::exists(file, ec) && fs::file_size(file, ec) > 0;
}

TEST(InterruptCli, SynthesizeInterruptedMidRunKeepsThePreviousOutputs) {
  const fs::path out = copy_of_recorded("mid_run");
  const auto before = snapshot(out);
  ASSERT_EQ(before.count("certificate.json"), 1u);
  const Child c = spawn(std::string("synthesize --task ") + kTask + " --certify --out " + out.string(), "mid_run");
  const fs::path staged = out / (".mcverify-staging-" + std::to_string(c.pid)) / "transcript.jsonl";
  ASSERT_TRUE(wait_until(c, [&] { return has_lines(staged); })) << "the run never recorded an answer";
  ASSERT_EQ(::kill(c.pid, SIGINT), 0);
  const CliRun r = wait_for(c);
  EXPECT_EQ(r.code, kInterruptedExit) << r.out << r.err;
  EXPECT_NE(r.err.find("interrupted by SIGINT during"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("nothing of this run was written"), std::string::npos) << r.err;
  // Byte for byte the previous outputs, and nothing else (no staging folder, no temporary file).
  EXPECT_EQ(snapshot(out), before);
}

TEST(InterruptCli, SynthesizeInterruptedInANewFolderLeavesNothing) {
  const fs::path out = temp_dir() / "fresh";
  const Child c = spawn(std::string("synthesize --task ") + kTask + " --certify --out " + out.string(), "fresh");
  ASSERT_TRUE(wait_until(c, [&] { return catches(c.pid, SIGTERM); }));
  ASSERT_EQ(::kill(c.pid, SIGTERM), 0);
  const CliRun r = wait_for(c);
  EXPECT_EQ(r.code, kInterruptedExit) << r.out << r.err;
  EXPECT_NE(r.err.find("interrupted by SIGTERM"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(out)) << "the folder this run created is removed again";
}

TEST(InterruptCli, VerifyInterruptedKeepsThePreviousCertificate) {
  const fs::path dir = temp_dir() / "verify";
  fs::create_directories(dir);
  const std::string cert = (dir / "certificate.json").string();
  write_file_atomic(cert, "{\"previous\": true}\n");
  const auto before = snapshot(dir);
  const Child c =
      spawn(std::string("verify --design ") + kDesign + " --task " + kTask + " --output " + cert, "verify");
  ASSERT_TRUE(wait_until(c, [&] { return catches(c.pid, SIGTERM); }));
  ASSERT_EQ(::kill(c.pid, SIGTERM), 0);
  const CliRun r = wait_for(c);
  EXPECT_EQ(r.code, kInterruptedExit) << r.out << r.err;
  EXPECT_NE(r.err.find("mcverify verify: interrupted by SIGTERM during"), std::string::npos) << r.err;
  EXPECT_EQ(snapshot(dir), before);
}

TEST(InterruptCli, InvarianceInterruptedWritesNoReport) {
  const fs::path dir = temp_dir() / "invariance";
  fs::create_directories(dir);
  const std::string report = (dir / "report.json").string();
  const Child c = spawn("invariance --spec tests/verify/data/di_filter.spec.json --threads 2 --output " + report,
                        "invariance");
  ASSERT_TRUE(wait_until(c, [&] { return catches(c.pid, SIGINT); }));
  ASSERT_EQ(::kill(c.pid, SIGINT), 0);
  const CliRun r = wait_for(c);
  EXPECT_EQ(r.code, kInterruptedExit) << r.out << r.err;
  EXPECT_NE(r.err.find("interrupted by SIGINT"), std::string::npos) << r.err;
  EXPECT_TRUE(snapshot(dir).empty());
}

TEST(InterruptCli, RiccatiInterruptedBetweenSolvesWritesNothing) {
  const std::string input = write_case("interrupt_care.json",
                                       R"({"kind": "care", "A": [[0, 1], [0, 0]], "B": [[0], [1]],
                                           "Q": [[1, 0], [0, 1]], "R": [[1]]})");
  const std::string output = (temp_dir() / "interrupt_care.out.json").string();
  const Child c = spawn("riccati --input " + input + " --repeat 1000000 --output " + output, "riccati");
  ASSERT_TRUE(wait_until(c, [&] { return catches(c.pid, SIGINT); }));
  ASSERT_EQ(::kill(c.pid, SIGINT), 0);
  const CliRun r = wait_for(c);
  EXPECT_EQ(r.code, kInterruptedExit) << r.out << r.err;
  EXPECT_NE(r.err.find("mcverify riccati: interrupted by SIGINT during"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(output));
}

TEST(InterruptCli, ReplayRefusesATruncatedTranscript) {
  const std::string text = read_text_file((recorded() / "transcript.jsonl").string());
  ASSERT_NE(text.find("\"transcript_end\""), std::string::npos) << "a finished run ends its transcript";
  // Everything but the end record: what a run interrupted after its last exchange would have left.
  const std::string cut = text.substr(0, text.rfind('\n', text.size() - 2) + 1);
  const std::string path = write_case("cut_transcript.jsonl", cut);
  const fs::path out = temp_dir() / "replay_cut";
  const CliRun r =
      run(std::string("synthesize --task ") + kTask + " --designer replay:" + path + " --out " + out.string());
  EXPECT_EQ(r.code, 2) << r.out << r.err;
  EXPECT_NE(r.err.find("cut_transcript.jsonl: incomplete transcript"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(out));
}

TEST(InterruptCli, ReplayIntoTheRecordingsFolderIsRefused) {
  const fs::path out = copy_of_recorded("replay_self");
  const auto before = snapshot(out);
  // The same file under another spelling is recognised too.
  const CliRun r = run(std::string("synthesize --task ") + kTask + " --certify --designer replay:" + out.string() +
                       "/./transcript.jsonl --out " + out.string());
  EXPECT_EQ(r.code, 2) << r.out << r.err;
  EXPECT_NE(r.err.find("which this run would replace with its own; give another --out"), std::string::npos) << r.err;
  EXPECT_EQ(snapshot(out), before);
  // Into another folder the replay runs and the recording stays as it was.
  const fs::path elsewhere = temp_dir() / "replay_elsewhere";
  const CliRun ok = run(std::string("synthesize --task ") + kTask + " --certify --designer replay:" + out.string() +
                        "/transcript.jsonl --out " + elsewhere.string());
  EXPECT_EQ(ok.code, 0) << ok.out << ok.err;
  EXPECT_EQ(snapshot(out), before);
}

TEST(InterruptCli, SynthesizeWithoutCertifyListsOnlyWhatItWrote) {
  // Over a certified run's folder: its certificate and trajectory are not this run's and are removed.
  const fs::path out = copy_of_recorded("uncertified");
  const CliRun r = run(std::string("synthesize --task ") + kTask + " --out " + out.string());
  EXPECT_EQ(r.code, 1) << r.out << r.err;  // nothing was verified: not certified
  const std::string listed = r.out.substr(r.out.find("written to "));
  EXPECT_NE(listed.find("design.py, transcript.jsonl, report.md, report.html"), std::string::npos) << r.out;
  EXPECT_EQ(listed.find("certificate"), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(out / "certificate.json"));
  EXPECT_FALSE(fs::exists(out / "trajectory.csv"));
  for (const char* f : {"design.py", "transcript.jsonl", "report.md", "report.html"})
    EXPECT_TRUE(fs::exists(out / f)) << f;
  const CliRun help = run("synthesize --help");
  EXPECT_EQ(help.code, 0);
  EXPECT_NE(help.out.find("always without --certify"), std::string::npos) << help.out;
  EXPECT_NE(help.out.find("130 when interrupted"), std::string::npos) << help.out;
}

}  // namespace
}  // namespace mcv::cli_test
