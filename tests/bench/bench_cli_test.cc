// `mcverify bench ablation` end to end on real syntheses (tests/bench/data/balance_quick.yaml: the balance task
// with small sample counts and a 5 s run): a 2-trial ablation, resumption after SIGINT giving the same
// results.jsonl, `mpirun -np 2` giving it byte for byte, replay of the recorded transcripts, and bad input.

#include <gtest/gtest.h>

#include <csignal>
#include <filesystem>
#include <sstream>

#include "cli_runner.h"
#include "core/io.h"

namespace mcv::cli_test {
namespace {

namespace fs = std::filesystem;

constexpr const char* kTask = "tests/bench/data/balance_quick.yaml";

std::string ablation_args(const std::string& out, const std::string& extra = "") {
  return std::string("bench ablation --tasks ") + kTask + " --modes full --trials 2 --seed 5 --out " + out + " " + extra;
}

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string l; std::getline(in, l);)
    if (!l.empty()) lines.push_back(l);
  return lines;
}

// One uninterrupted single-process run, shared by the tests that compare against it.
const std::string& reference_results() {
  static const std::string results = [] {
    const std::string out = (temp_dir() / "reference").string();
    const CliRun r = run(ablation_args(out, "--jobs 2"));
    EXPECT_EQ(r.code, 0) << r.err;
    return read_text_file(out + "/results.jsonl");
  }();
  return results;
}

TEST(BenchCli, TwoTrialAblationRecordsEveryStageAndWritesTheTables) {
  const std::string& results = reference_results();
  const std::vector<std::string> lines = lines_of(results);
  ASSERT_EQ(lines.size(), 2u) << results;
  for (std::size_t i = 0; i < lines.size(); ++i) {
    const Json j = Json::parse(lines[i]);
    EXPECT_EQ(j["trial"], static_cast<int>(i));
    EXPECT_EQ(j["mode"], "full");
    EXPECT_EQ(j["designer"], "builtin");
    // The builtin designer's design is the admissible LQR strategy, certified and successful.
    EXPECT_EQ(j["stages"]["design"], true) << lines[i];
    EXPECT_EQ(j["stages"]["implementation"], true);
    EXPECT_EQ(j["stages"]["execution"], true);
    EXPECT_EQ(j["obligations"]["plant_stability"], "certified");
    EXPECT_EQ(j["strategy"]["task_controller"], "LQRController");
  }
  EXPECT_NE(Json::parse(lines[0])["seed"], Json::parse(lines[1])["seed"]);
  const fs::path out = temp_dir() / "reference";
  const std::string md = read_text_file((out / "table.md").string());
  EXPECT_NE(md.find("| balance_quick | full | 2 | 2/2 | 2/2 | 2/2 | 2/2 | none | 0/2 |"), std::string::npos) << md;
  const Json manifest = parse_json(read_text_file((out / "bench.json").string()), "bench.json");
  EXPECT_EQ(manifest["designer"], "builtin");
  EXPECT_EQ(manifest["seed"], 5);
  EXPECT_EQ(manifest["tasks"]["balance_quick"].get<std::string>().size(), 64u);
  EXPECT_TRUE(fs::exists(out / "index.html"));
  EXPECT_TRUE(fs::exists(out / "table.csv"));
  for (const char* f : {"transcript.jsonl", "design.py", "certificate.json"})
    EXPECT_TRUE(fs::exists(out / "trials" / "balance_quick" / "full" / "1" / f)) << f;
  EXPECT_FALSE(fs::exists(out / "results.part-0.jsonl"));
}

TEST(BenchCli, ResumesAfterSigintWithTheSameResults) {
  const std::string out = (temp_dir() / "interrupted").string();
  const Child c = spawn(ablation_args(out, "--jobs 1"), "interrupted");
  const fs::path part = fs::path(out) / "results.part-0.jsonl";
  // Interrupt once the first trial's record is on disk (a synchronisation with the child, not a timing bound).
  ASSERT_TRUE(wait_until(c, [&] { return fs::exists(part) && lines_of(read_text_file(part.string())).size() >= 1; },
                         std::chrono::seconds(600)));
  ::kill(c.pid, SIGINT);
  const CliRun stopped = wait_for(c);
  if (stopped.code == 0) GTEST_SKIP() << "the second trial finished before the signal arrived";
  EXPECT_EQ(stopped.code, 130) << stopped.err;
  EXPECT_FALSE(fs::exists(fs::path(out) / "results.jsonl"));
  const CliRun resumed = run(ablation_args(out));
  EXPECT_EQ(resumed.code, 0) << resumed.err;
  EXPECT_NE(resumed.out.find("1 already in"), std::string::npos) << resumed.out;
  EXPECT_EQ(read_text_file(out + "/results.jsonl"), reference_results());
}

TEST(BenchCli, MpirunWithTwoRanksWritesTheSameResultsByteForByte) {
  const std::string out = (temp_dir() / "mpi").string();
  // Open MPI refuses to start as root unless told; CI runs tests as root (set for this command only).
  const CliRun r = run(ablation_args(out), "OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 "
                                          "mpirun --oversubscribe -np 2");
  ASSERT_EQ(r.code, 0) << r.err << r.out;
  EXPECT_NE(r.out.find("on 2 process(es)"), std::string::npos) << r.out;
  EXPECT_EQ(read_text_file(out + "/results.jsonl"), reference_results());
}

TEST(BenchCli, ReplayOfTheRecordedTranscriptsGivesTheSameDesigns) {
  reference_results();
  const std::string recorded = (temp_dir() / "reference").string(), out = (temp_dir() / "replayed").string();
  const CliRun r = run(ablation_args(out, "--designer replay:" + recorded));
  ASSERT_EQ(r.code, 0) << r.err;
  const std::vector<std::string> a = lines_of(reference_results()), b = lines_of(read_text_file(out + "/results.jsonl"));
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(Json::parse(a[i])["design_sha256"], Json::parse(b[i])["design_sha256"]);
    EXPECT_EQ(Json::parse(b[i])["designer"], "replay:" + recorded);
  }
  // Resuming into a folder of another designer's results would mix two runs.
  const CliRun mixed = run(ablation_args(out));
  EXPECT_EQ(mixed.code, 2);
  EXPECT_NE(mixed.err.find("resuming would mix two runs"), std::string::npos) << mixed.err;
}

TEST(BenchCli, GeneraliseExecutesOnlyWhatItCertifiedOnThePerturbedTask) {
  reference_results();
  const std::string design = (temp_dir() / "reference/trials/balance_quick/full/0/design.py").string();
  const std::string out = (temp_dir() / "generalise").string();
  const CliRun r = run(std::string("bench generalise --task ") + kTask + " --design " + design +
                       " --trials 1 --seed 3 --jobs 2 --out " + out);
  ASSERT_EQ(r.code, 0) << r.err;
  const std::vector<std::string> lines = lines_of(read_text_file(out + "/results.jsonl"));
  ASSERT_EQ(lines.size(), 3u);  // pole_mass, cart_mass, initial_pole_angle: one trial each
  int executed = 0;
  for (const std::string& l : lines) {
    const Json j = Json::parse(l);
    if (j["executed"].get<bool>()) {
      ++executed;
      EXPECT_TRUE(j["certified"].get<bool>()) << l;  // nothing uncertified ran
      EXPECT_TRUE(j["gate_open"].get<bool>()) << l;
    } else {
      EXPECT_TRUE(j["succeeded"].is_null()) << l;
    }
    const fs::path trial = fs::path(out) / "trials" / j["parameter"].get<std::string>() / "0";
    EXPECT_TRUE(fs::exists(trial / "task.yaml"));
    EXPECT_TRUE(fs::exists(trial / "certificate.json"));
  }
  // The cart mass changes what the LQR pushes against only a little: the nominal design certifies there.
  EXPECT_GE(executed, 1) << read_text_file(out + "/table.md");
  EXPECT_NE(read_text_file(out + "/table.md").find("| cart_mass | [0.05, 0.5] | 1 | 1/1 | 1/1 | 1/1 |"),
            std::string::npos);
}

// The original study's protocol: every perturbed task designed afresh. The designer sees the new attribute only
// through the prompts, so the cart-mass trial's design differs from the nominal task's; nothing uncertified runs.
TEST(BenchCli, GeneraliseWithADesignerRedesignsEveryTrialFromThePrompts) {
  const std::string nominal = Json::parse(lines_of(reference_results())[0])["design_sha256"].get<std::string>();
  const std::string out = (temp_dir() / "generalise-redesign").string();
  const CliRun r = run(std::string("bench generalise --task ") + kTask + " --designer builtin --trials 1 --seed 3 "
                       "--jobs 2 --out " + out);
  ASSERT_EQ(r.code, 0) << r.err;
  const std::vector<std::string> lines = lines_of(read_text_file(out + "/results.jsonl"));
  ASSERT_EQ(lines.size(), 3u);
  for (const std::string& l : lines) {
    const Json j = Json::parse(l);
    EXPECT_GE(j["answers"].get<int>(), 3) << l;  // one answer per dialogue at least: a real synthesis
    if (j["executed"].get<bool>()) {
      EXPECT_TRUE(j["certified"].get<bool>() && j["gate_open"].get<bool>()) << l;
    }
    const fs::path trial = fs::path(out) / "trials" / j["parameter"].get<std::string>() / "full" / "0";
    for (const char* f : {"task.yaml", "transcript.jsonl", "design.py"}) EXPECT_TRUE(fs::exists(trial / f)) << trial;
    if (j["parameter"] == "cart_mass") {
      EXPECT_NE(j["design_sha256"].get<std::string>(), nominal) << "the new cart mass did not reach the design";
      EXPECT_TRUE(j["succeeded"].get<bool>()) << l;
    }
  }
  const Json manifest = parse_json(read_text_file(out + "/bench.json"), "bench.json");
  EXPECT_EQ(manifest["designer"], "builtin");
  EXPECT_EQ(manifest["mode"], "full");
  EXPECT_NE(read_text_file(out + "/table.md").find("a new design per trial"), std::string::npos);
}

// The fault model: a stubborn designer's faulty designs never execute; a repairing one's end certified and
// successful. Every executed design is certified (gate open) and no faulty design executes and fails.
TEST(BenchCli, FaultyDesignerIsStoppedWhenStubbornAndRepairedWhenRepairing) {
  for (const std::string repair : {"0", "1"}) {
    const std::string out = (temp_dir() / ("faulty" + repair)).string();
    const CliRun r = run(std::string("bench ablation --tasks ") + kTask + " --modes full --trials 2 --seed 11 --jobs 2 "
                         "--designer faulty:wrong_sign_model=0.5,degrees_for_radians=0.5,repair=" + repair +
                         " --out " + out);
    ASSERT_EQ(r.code, 0) << r.err;
    const Json manifest = parse_json(read_text_file(out + "/bench.json"), "bench.json");
    EXPECT_TRUE(manifest["designer_is_fault_model"].get<bool>());
    for (const std::string& l : lines_of(read_text_file(out + "/results.jsonl"))) {
      const Json j = Json::parse(l);
      ASSERT_TRUE(j["fault"]["applied"].get<bool>()) << l;
      EXPECT_NE(j["designer_detail"].get<std::string>().find("a fault model, not an LLM"), std::string::npos);
      if (repair == "0") {
        EXPECT_FALSE(j["gate_open"].get<bool>()) << l;
        EXPECT_TRUE(j["succeeded"].is_null()) << l;  // nothing executed
      } else {
        EXPECT_TRUE(j["fault"]["repaired"].get<bool>()) << l;
        EXPECT_TRUE(j["stages"]["execution"].get<bool>()) << l;
      }
    }
    EXPECT_NE(read_text_file(out + "/table.md").find("a fault model standing in for an LLM, not an LLM"),
              std::string::npos);
  }
}

// The verifier ablation on a small population: faulty members never certified and failing when run, the correct
// copy certified and run from fresh starts of the initial-state set; the tables state each step.
TEST(BenchCli, VerifierPopulationSeparatesFaultyFromCorrectDesigns) {
  reference_results();
  const std::string design = (temp_dir() / "reference/trials/balance_quick/full/0/design.py").string();
  const std::string out = (temp_dir() / "verifier").string();
  const CliRun r = run(std::string("bench verifier --task ") + kTask + " --design " + design +
                       " --designs 2 --correct 1 --fresh 2 --jobs 2 --budget 120 --out " + out);
  ASSERT_EQ(r.code, 0) << r.err;
  const std::vector<std::string> lines = lines_of(read_text_file(out + "/results.jsonl"));
  ASSERT_EQ(lines.size(), 3u);
  for (const std::string& l : lines) {
    const Json j = Json::parse(l);
    const bool faulty = !j["kind"].get<std::string>().empty();
    EXPECT_EQ(j["certified"].get<bool>(), !faulty) << l;  // wrong_sign_model and swapped_state_order, then correct
    EXPECT_EQ(j["succeeded"].get<bool>(), !faulty) << l;
    EXPECT_EQ(j["fresh"]["runs"].get<int>(), faulty ? 0 : 2) << l;  // fresh starts only for certified members
    EXPECT_EQ(j["fresh"]["failed"].get<int>(), 0) << l;
  }
  const std::string table = read_text_file(out + "/table.md");
  for (const char* part : {"| wrong_sign_model | wrong sign | 1 | 0/1 |", "| correct | 1 | 2 | 0 | 0 |",
                           "## Each obligation left out", "| 1 | 0 | 0 | 0 |"})
    EXPECT_NE(table.find(part), std::string::npos) << part << "\n" << table;
}

TEST(BenchCli, BadInputIsExit2WithTheFlagNamed) {
  const std::string out = (temp_dir() / "bad").string();
  struct Case {
    std::string args, expect;
  };
  const std::string file = write_case("not_a_folder", "x");
  for (const Case& c : std::vector<Case>{
           {"bench ablation --tasks balanse --out " + out, "did you mean \"balance\""},
           {"bench ablation --tasks balance --modes full,ful --out " + out, "--modes: unknown mode \"ful\""},
           {"bench ablation --tasks balance --designer bogus --out " + out, "--designer: expected"},
           {"bench ablation --tasks balance --designer faulty:x --out " + out, "expected KIND=RATE or repair=P"},
           {"bench ablation --tasks balance --designer faulty:wrong_sing_model=0.5 --out " + out,
            "did you mean \"wrong_sign_model\""},
           {"bench ablation --tasks balance --trials 0 --out " + out, "--trials: expected 1 to 1000"},
           {"bench ablation --tasks balance --designer replay:/no/such/dir --out " + out, "not a folder"},
           {"bench ablation --tasks balance --out " + file + "/sub", "--out"},
           {"bench ablaton --tasks balance --out " + out, "did you mean \"ablation\""},
           {"bench generalise --task tasks/balance.yaml --design /no/such/design.py --out " + out, "design.py"},
           {"bench generalise --task tasks/balance.yaml --out " + out, "expected exactly one of --design"},
           {"bench generalise --task tasks/balance.yaml --designer builtin --mode ful --out " + out, "--mode"},
           {"bench generalise --task tasks/balance.yaml --designer bogus --out " + out, "--designer: expected"},
           {"bench verifier --task tasks/balance.yaml --design tasks/balance.yaml --fresh -1 --out " + out, "--fresh: expected 0 to 10000"}}) {
    const CliRun r = run(c.args);
    EXPECT_EQ(r.code, 2) << c.args << "\n" << r.err;
    EXPECT_NE(r.err.find(c.expect), std::string::npos) << c.args << "\n" << r.err;
  }
  EXPECT_FALSE(fs::exists(out));
}

}  // namespace
}  // namespace mcv::cli_test
