// The benchmark harness's parts without a synthesis: trial records, seeds, the design stage, the results files
// (resumption, torn lines, consistency) and the tables. The end-to-end runs are in bench_cli_test.cc.

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <set>

#include "benchmarks/harness/ablation.h"
#include "benchmarks/harness/designers.h"
#include "benchmarks/harness/generalise.h"
#include "benchmarks/harness/results_store.h"
#include "benchmarks/harness/tables.h"
#include "core/error.h"
#include "core/io.h"
#include "exec/task_spec.h"

namespace mcv::bench {
namespace {

namespace fs = std::filesystem;

fs::path scratch(const std::string& name) {
  const fs::path p = fs::temp_directory_path() / ("mcv_bench_test_" + std::to_string(::getpid())) / name;
  fs::remove_all(p);
  fs::create_directories(p);
  return p;
}

TrialRecord record(const std::string& mode, int index, bool ok) {
  TrialRecord r;
  r.key = {"balance", mode, index};
  r.task_sha256 = "abc";
  r.seed = trial_seed(7, r.key);
  r.designer = "builtin";
  r.design = mode == "api" ? std::nullopt : std::optional<bool>(ok);
  r.implementation = ok;
  r.execution = ok;
  r.certified = ok;
  r.obligations = {{"riccati", "certified"}, {"plant_stability", ok ? "certified" : "refuted"}};
  r.reflections = ok ? 0 : 3;
  r.unsafe_stopped = !ok;
  r.verdict = ok ? "certified and succeeded" : "refuted: plant_stability";
  return r;
}

TEST(TrialRecord, JsonRoundTripKeepsEveryField) {
  TrialRecord r = record("full", 3, false);
  r.succeeded = false;
  r.strategy = {{"task_model", "linear"}};
  r.error = "";
  const TrialRecord back = TrialRecord::from_json(r.to_json(), "test");
  EXPECT_EQ(back.to_json().dump(), r.to_json().dump());
  EXPECT_EQ(back.refuted(), std::vector<std::string>{"plant_stability"});
}

TEST(TrialRecord, MalformedRecordNamesTheField) {
  Json j = record("full", 0, true).to_json();
  j.erase("seed");
  try {
    TrialRecord::from_json(j, "results.jsonl: line 4");
    FAIL() << "accepted a record without a seed";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("results.jsonl: line 4: field \"seed\""), std::string::npos) << e.what();
  }
}

TEST(TrialSeed, DependsOnEveryPartOfTheKeyAndOnTheBenchSeedOnly) {
  std::set<std::uint64_t> seeds;
  for (const std::string mode : {"api", "full"})
    for (int i = 0; i < 50; ++i) seeds.insert(trial_seed(1, {"balance", mode, i}));
  seeds.insert(trial_seed(2, {"balance", "full", 0}));
  seeds.insert(trial_seed(1, {"balance2", "full", 0}));
  EXPECT_EQ(seeds.size(), 102u);
  EXPECT_EQ(trial_seed(1, {"balance", "full", 3}), trial_seed(1, {"balance", "full", 3}));
}

TEST(DesignStage, JudgedAgainstTheTaskFilesAdmissibleStrategies) {
  const exec::TaskSpec task = exec::load_task_spec("tasks/balance.yaml");
  ASSERT_EQ(task.admissible_strategies.size(), 2u);
  std::string note;
  StageFacts lqr{true, "linear", "LQRController", "PoseForceController"};
  EXPECT_EQ(judge_design_stage(task, "full", lqr, note), std::optional<bool>(true));
  EXPECT_NE(note.find("admissible: linear model, LQRController"), std::string::npos) << note;
  StageFacts pid{true, "placeholder", "PIDController", "PoseForceController"};
  EXPECT_EQ(judge_design_stage(task, "full", pid, note), std::optional<bool>(false));
  EXPECT_NE(note.find("not admissible"), std::string::npos) << note;
  StageFacts stiffness{true, "linear", "LQRController", "JointStiffnessController"};
  EXPECT_EQ(judge_design_stage(task, "full", stiffness, note), std::optional<bool>(false));
  EXPECT_EQ(judge_design_stage(task, "full", StageFacts{}, note), std::optional<bool>(false));
  EXPECT_EQ(judge_design_stage(task, "api", lqr, note), std::nullopt);
  EXPECT_EQ(judge_design_stage(task, "hierarchy", lqr, note), std::nullopt);
}

TEST(AdmissibleStrategies, UnknownTemplateNameIsAnInputErrorWithTheClosestName) {
  const fs::path dir = scratch("admissible");
  std::string text = read_text_file("tasks/balance.yaml");
  const std::size_t at = text.find("tracking_controller: PoseForceController");
  text.replace(at, std::string("tracking_controller: PoseForceController").size(),
               "tracking_controller: PoseForceControler");
  write_file_atomic((dir / "t.yaml").string(), text);
  try {
    exec::load_task_spec((dir / "t.yaml").string());
    FAIL() << "accepted an unknown template";
  } catch (const InputError& e) {
    const std::string w = e.what();
    EXPECT_NE(w.find("admissible_strategies[0].tracking_controller"), std::string::npos) << w;
    EXPECT_NE(w.find("did you mean \"PoseForceController\""), std::string::npos) << w;
  }
}

TEST(ResultsStore, TornLinesOfPartFilesAreIgnoredAndTheFirstRecordPerTrialWins) {
  const fs::path dir = scratch("store");
  {
    PartWriter p(dir.string(), 1);
    p.append(record("full", 0, true));
  }
  {
    std::ofstream torn(dir / "results.part-1.jsonl", std::ios::app);
    torn << "{\"task\": \"bal";  // a writer killed mid-line
  }
  {
    PartWriter p(dir.string(), 1);  // starts on a fresh line
    p.append(record("full", 1, false));
    p.append(record("full", 0, false));  // a second record of trial 0: ignored
  }
  const std::vector<TrialRecord> got = read_records(dir.string());
  ASSERT_EQ(got.size(), 2u);
  EXPECT_EQ(got[0].key.id(), "balance/full/0");
  EXPECT_TRUE(got[0].execution);
  EXPECT_EQ(got[1].key.id(), "balance/full/1");
  write_results(dir.string(), got);
  EXPECT_FALSE(fs::exists(dir / "results.part-1.jsonl"));
  EXPECT_EQ(read_records(dir.string()).size(), 2u);
}

// A trial whose designer service failed is run again on resume; its new record, appended to a part file, replaces
// the failed one that results.jsonl holds (else the re-run would be lost and the trial run on every resume).
TEST(ResultsStore, ARerunOfAFailedTrialReplacesItsFailedRecord) {
  const fs::path dir = scratch("rerun");
  TrialRecord failed = record("full", 0, false);
  failed.error = "connection refused";
  write_results(dir.string(), {failed, record("full", 1, true)});
  {
    PartWriter p(dir.string(), 0);
    p.append(record("full", 0, true));
  }
  const std::vector<TrialRecord> got = read_records(dir.string());
  ASSERT_EQ(got.size(), 2u);
  EXPECT_EQ(got[0].key.id(), "balance/full/0");
  EXPECT_TRUE(got[0].error.empty());
  EXPECT_TRUE(got[0].execution);
}

TEST(ResultsStore, MalformedResultsFileNamesFileAndLine) {
  const fs::path dir = scratch("malformed");
  write_file_atomic((dir / "results.jsonl").string(), record("full", 0, true).to_json().dump() + "\nnot json\n");
  try {
    read_records(dir.string());
    FAIL() << "accepted a malformed results.jsonl";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("results.jsonl: line 2"), std::string::npos) << e.what();
  }
}

TEST(Tables, CountStagesRefutationsAndReflectionsPerTaskAndMode) {
  const std::vector<TrialRecord> records = {record("full", 0, true), record("full", 1, false), record("api", 0, false)};
  const std::vector<AblationRow> rows = aggregate(records);
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[0].mode, "full");
  EXPECT_EQ(rows[0].trials, 2);
  EXPECT_EQ(rows[0].design_judged, 2);
  EXPECT_EQ(rows[0].design, 1);
  EXPECT_EQ(rows[0].execution, 1);
  EXPECT_EQ(rows[0].unsafe_stopped, 1);
  EXPECT_EQ(rows[0].refuted.at("plant_stability"), 1);
  EXPECT_DOUBLE_EQ(rows[0].reflections_mean, 1.5);
  EXPECT_EQ(rows[1].design_judged, 0);
  const Json manifest{{"designer", "builtin"}, {"seed", 7}, {"trials", 2}, {"version", "0"}};
  const std::string md = ablation_markdown(rows, manifest);
  EXPECT_NE(md.find("| balance | full | 2 | 1/2 | 1/2 | 1/2 | 1/2 | plant_stability 1 | 1/2 | 1.5 (max 3) | 0 |"),
            std::string::npos) << md;
  EXPECT_NE(md.find("| balance | api | 1 | n/a |"), std::string::npos) << md;
  EXPECT_NE(md.find("not bundled"), std::string::npos);
  const std::string csv = ablation_csv(rows);
  EXPECT_NE(csv.find("balance,full,2,2,1,1,1,1,1,1,1.5,3,0,plant_stability 1\n"), std::string::npos) << csv;
  const std::string html = ablation_html(rows, manifest);
  EXPECT_NE(html.find("<h2>The original study</h2>"), std::string::npos);
  EXPECT_EQ(html.find("<script"), std::string::npos);
}

TEST(ResolveTask, NamesResolveInTheTasksFolderAndUnknownOnesSuggest) {
  EXPECT_EQ(resolve_task_file("balance", "tasks"), "tasks/balance.yaml");
  EXPECT_EQ(resolve_task_file("tests/bench/data/balance_quick.yaml", "tasks"), "tests/bench/data/balance_quick.yaml");
  try {
    resolve_task_file("balanse", "tasks");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("did you mean \"balance\""), std::string::npos) << e.what();
  }
}

TEST(FaultyDesigner, RatesParseWithTheKindsNamedAndPickIsSeeded) {
  const DesignerSpec all = DesignerSpec::parse("faulty");
  EXPECT_EQ(all.kind, DesignerSpec::Kind::kFaulty);
  EXPECT_EQ(all.faults.rates.size(), synth::fault_kinds().size());
  EXPECT_EQ(all.faults.repair, 1.0);
  const DesignerSpec two = DesignerSpec::parse("faulty:wrong_sign_model=0.25,degrees_for_radians=0.25,repair=0.5");
  ASSERT_EQ(two.faults.rates.size(), 2u);
  EXPECT_EQ(two.faults.repair, 0.5);
  // Half the trials carry no fault; the draw depends on the seed only.
  int none = 0, sign = 0;
  for (std::uint64_t seed = 1; seed <= 4000; ++seed) {
    const std::string k = two.faults.pick(seed);
    EXPECT_EQ(k, two.faults.pick(seed));
    none += k.empty();
    sign += k == "wrong_sign_model";
  }
  // Binomial(4000, 0.5) and (4000, 0.25): 6 standard deviations are 190 and 164.
  EXPECT_NEAR(none, 2000, 190);
  EXPECT_NEAR(sign, 1000, 164);
  const auto error_of = [](const std::string& text) {
    try {
      DesignerSpec::parse(text);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_NE(error_of("faulty:wrong_sign_modle=0.5").find("did you mean \"wrong_sign_model\""), std::string::npos);
  EXPECT_NE(error_of("faulty:wrong_sign_model=0.7,degrees_for_radians=0.7").find("sum to more than 1"),
            std::string::npos);
  EXPECT_NE(error_of("faulty:repair=1.5").find("expected a probability in [0, 1]"), std::string::npos);
  EXPECT_NE(error_of("faulty:repair").find("expected KIND=RATE or repair=P"), std::string::npos);
}

TEST(Generalise, PerturbedTaskSetsTheParameterExactlyAndWidensTheInitialSet) {
  const fs::path dir = scratch("perturbed");
  const std::string text = read_text_file("tasks/balance.yaml");
  write_file_atomic((dir / "mass.yaml").string(), perturbed_task_text(text, "pole_mass", 0.123456789012345678));
  const exec::TaskSpec mass = exec::load_task_spec((dir / "mass.yaml").string());
  ASSERT_NE(mass.scene.find<models::CartPoleSpec>(), nullptr);
  EXPECT_EQ(mass.scene.find<models::CartPoleSpec>()->pole_mass, 0.123456789012345678);  // bit for bit (%.17g)
  EXPECT_EQ(mass.admissible_strategies.size(), 2u);                 // everything else kept
  write_file_atomic((dir / "angle.yaml").string(), perturbed_task_text(text, "initial_pole_angle", -0.4));
  const exec::TaskSpec angle = exec::load_task_spec((dir / "angle.yaml").string());
  EXPECT_EQ(angle.initial_joints.at("PolePin"), -0.4);
  // balance.yaml's sampled claims draw PolePin from [-0.1, 0.1]; the perturbed start must be inside the set.
  EXPECT_EQ(angle.initial_set.joints.at("PolePin"), std::make_pair(-0.4, 0.4));
  EXPECT_THROW(perturbed_task_text(text, "gravity", 1.0), InputError);
  EXPECT_THROW(perturbed_task_text(text, "door.mass", 1.0), InputError);  // no door in this task
}

// The door's ranges of the original study (issue 11): any numeric scene parameter varies through the scene
// registry, and the door keeps a trial well posed: a true radius beyond the stated range widens the range the
// designer is told (to contain the truth, as in the nominal task), a handle anywhere on the slab is admitted.
TEST(Generalise, TheDoorsSceneParametersVaryAndTheStatedRadiusRangeContainsTheTruth) {
  const fs::path dir = scratch("perturbed-door");
  const std::string text = read_text_file("tasks/open_door.yaml");
  const std::string wide = perturbed_task_text(text, "radius", 0.65);
  EXPECT_NE(wide.find("the stated radius range widened to [0.3, 0.65] m"), std::string::npos) << wide.substr(0, 300);
  write_file_atomic((dir / "radius.yaml").string(), wide);
  const exec::TaskSpec r = exec::load_task_spec((dir / "radius.yaml").string());
  const models::DoorSpec* door = r.scene.find<models::DoorSpec>();
  ASSERT_NE(door, nullptr);
  EXPECT_EQ(door->radius, 0.65);
  EXPECT_EQ(door->radius_lower, 0.3);
  EXPECT_EQ(door->radius_upper, 0.65);
  EXPECT_NE(r.description.find("This is a generalisation trial"), std::string::npos);
  // Inside the range nothing else changes.
  write_file_atomic((dir / "inside.yaml").string(), perturbed_task_text(text, "radius", 0.35));
  const exec::TaskSpec in = exec::load_task_spec((dir / "inside.yaml").string());
  EXPECT_EQ(in.scene.find<models::DoorSpec>()->radius_upper, 0.5);
  for (const double h : {0.3, 0.75}) {
    write_file_atomic((dir / "height.yaml").string(), perturbed_task_text(text, "handle_height", h));
    EXPECT_EQ(exec::load_task_spec((dir / "height.yaml").string()).scene.find<models::DoorSpec>()->handle_height, h);
  }
  write_file_atomic((dir / "mass.yaml").string(), perturbed_task_text(text, "door.mass", 30.0));
  EXPECT_EQ(exec::load_task_spec((dir / "mass.yaml").string()).scene.find<models::DoorSpec>()->mass, 30.0);
  // Off the slab is not a door task: the loaded trial names the field.
  write_file_atomic((dir / "off.yaml").string(), perturbed_task_text(text, "handle_height", 1.5));
  try {
    exec::load_task_spec((dir / "off.yaml").string());
    ADD_FAILURE() << "a handle above the slab was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("field \"scene.door.handle_height\" (line 9): expected the handle on the slab"),
              std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace mcv::bench
