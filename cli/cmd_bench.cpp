// mcverify bench ablation --tasks T,... --modes M,... --trials N --designer D --seed S --out DIR [--jobs J]:
// the benchmark harness (benchmarks/harness/ablation.h). Under `mpirun -np K mcverify bench ...` the trials are
// shared across the K ranks and rank 0 writes the same files one process writes.

#include <unistd.h>

#include <iostream>
#include <memory>

#include "benchmarks/harness/ablation.h"
#include "benchmarks/harness/generalise.h"
#include "benchmarks/harness/tables.h"
#include "benchmarks/harness/verifier.h"
#include "cli/command.h"
#include "cli/llm_options.h"
#include "core/error.h"
#include "synth/faults.h"

namespace {

std::string fault_kind_names() {
  std::string s;
  for (const mcv::synth::FaultKind& k : mcv::synth::fault_kinds()) s += (s.empty() ? "" : ", ") + k.name;
  return s;
}

struct AblationArgs {
  std::vector<std::string> tasks, modes = {"api", "hierarchy", "template", "full"};
  std::string designer = "builtin", out, prompts, tasks_dir = "tasks";
  int trials = 10, jobs = 1, max_reflections = 3, max_parameter_rounds = 4;
  std::uint64_t seed = 1;
  mcv::cli::LlmFlags llm;
  bool json = false;
};

void print_summary(const mcv::bench::AblationSummary& s, const mcv::bench::AblationOptions& o, int ranks, bool json) {
  const std::vector<mcv::bench::AblationRow> rows = mcv::bench::aggregate(s.records);
  if (json) {
    mcv::Json j{{"out", o.settings.out}, {"planned", s.planned}, {"skipped", s.skipped}, {"ranks", ranks},
                {"table", mcv::Json::array()}};
    for (const auto& r : rows)
      j["table"].push_back({{"task", r.task}, {"mode", r.mode}, {"trials", r.trials}, {"design", r.design},
                            {"design_judged", r.design_judged}, {"implementation", r.implementation},
                            {"execution", r.execution}, {"certified", r.certified},
                            {"unsafe_stopped", r.unsafe_stopped}, {"designer_failures", r.errors}});
    mcv::cli::emit_json(j, "");
    return;
  }
  std::cout << "bench ablation: " << s.planned << " trial(s) planned, " << s.skipped
            << " already in " << o.settings.out << "/ (skipped), the rest run on " << ranks << " process(es)\n";
  for (const auto& r : rows)
    std::cout << "  " << r.task << " / " << r.mode << ": design "
              << (r.design_judged ? std::to_string(r.design) + "/" + std::to_string(r.design_judged) : "n/a")
              << ", implementation " << r.implementation << "/" << r.trials << ", execution " << r.execution << "/"
              << r.trials << ", unsafe stopped by the gate " << r.unsafe_stopped << "\n";
  std::cout << "written to " << o.settings.out << "/: results.jsonl, table.md, table.csv, index.html, bench.json, "
            << "trials/\n";
}

mcv::cli::RunFn setup_ablation(CLI::App& sub) {
  auto a = std::make_shared<AblationArgs>();
  sub.add_option("--tasks", a->tasks, "tasks, comma-separated: names in --tasks-dir (balance) or task files")
      ->required()->delimiter(',');
  sub.add_option("--modes", a->modes, "prompt modes, comma-separated (default api,hierarchy,template,full)")
      ->delimiter(',');
  sub.add_option("--trials", a->trials, "trials per task and mode (default 10, at most 1000)");
  sub.add_option("--designer", a->designer,
                 "builtin (default), llm (the --llm-* flags and MCVERIFY_LLM_* environment), replay:DIR (the "
                 "transcripts of a previous benchmark's --out), or faulty[:RATES]: the builtin designer's answers "
                 "with one seeded fault per trial, a fault model standing in for an LLM (RATES: KIND=RATE,... and "
                 "repair=P, the chance per reflection round of sending the correct block; plain faulty: every kind "
                 "equally likely, repair=1; kinds: " + fault_kind_names() + ")");
  sub.add_option("--seed", a->seed, "benchmark seed (default 1): every trial's seed derives from it");
  sub.add_option("--out", a->out, "output folder (resumable: trials already recorded there are skipped)")->required();
  sub.add_option("--jobs", a->jobs, "trials at once on this process (threads; default 1); results do not depend on it");
  sub.add_option("--tasks-dir", a->tasks_dir, "folder of task files for --tasks names (default tasks)");
  sub.add_option("--prompts", a->prompts, "folder of the prompt texts (default: the installed prompts/)");
  sub.add_option("--max-reflections", a->max_reflections, "reflection rounds of the strategy and data-flow dialogues");
  sub.add_option("--max-parameter-rounds", a->max_parameter_rounds, "evaluated answers of the parameter dialogue");
  mcv::cli::add_llm_options(sub, a->llm);
  sub.add_flag("--json", a->json, "print the summary as JSON");
  sub.footer(std::string("Writes into --out: results.jsonl (one record per trial, plan order), table.md, table.csv, "
                         "index.html (the tables), bench.json (designer, settings, seed, version, task hashes) and "
                         "trials/<task>/<mode>/<trial>/ (transcript.jsonl, design.py, certificate.json). Completed "
                         "trials are appended to results.part-<rank>.jsonl as they end, so an interrupted run "
                         "resumes. Under mpirun the ranks share the trials; rank 0 writes the same files. Exit 0 "
                         "when every planned trial has a record, whatever its outcome (the tables are the result; a "
                         "trial whose designer service failed is recorded with the error and run again by the next "
                         "run); 2 for bad input; 130 when interrupted (completed trials are kept).\n") +
             mcv::cli::kExitCodesHelp);
  return [a]() -> int {
    mcv::bench::AblationOptions o;
    o.tasks = a->tasks;
    o.modes = a->modes;
    o.trials = a->trials;
    o.seed = a->seed;
    o.jobs = a->jobs;
    o.tasks_dir = a->tasks_dir;
    o.settings.designer = mcv::bench::DesignerSpec::parse(a->designer);
    if (o.settings.designer.kind == mcv::bench::DesignerSpec::Kind::kLlm) o.settings.designer.llm = mcv::cli::llm_config_from(a->llm);
    o.settings.prompts_dir = a->prompts;
    o.settings.out = a->out;
    o.settings.max_reflections = a->max_reflections;
    o.settings.max_parameter_rounds = a->max_parameter_rounds;
    const mcv::bench::Ranks ranks;
    if (ranks.rank() == 0 && isatty(STDERR_FILENO))
      o.progress = [](const std::string& what) { std::cerr << "\r\033[K  bench: " << what << std::flush; };
    const mcv::bench::AblationSummary s = mcv::bench::run_ablation(o, ranks);
    if (o.progress) std::cerr << "\r\033[K";
    if (ranks.rank() == 0) print_summary(s, o, ranks.size(), a->json);
    return 0;
  };
}

struct GeneraliseArgs {
  mcv::bench::GeneraliseOptions o;
  std::string designer;
  mcv::cli::LlmFlags llm;
};

mcv::cli::RunFn setup_generalise(CLI::App& sub) {
  auto a = std::make_shared<GeneraliseArgs>();
  mcv::bench::GeneraliseOptions& o = a->o;
  sub.add_option("--task", o.task_file, "task file with generalisation.ranges (tasks/NAME.yaml)")->required();
  CLI::Option* design =
      sub.add_option("--design", o.design_file, "design file of a certified design of the task (design.py), run "
                                                "unchanged on every perturbed task");
  CLI::Option* designer = sub.add_option(
      "--designer", a->designer,
      "instead of --design: a new design per trial by this designer (builtin, llm, replay:DIR of a previous "
      "sweep's --out, faulty[:RATES]; as in bench ablation), the original study's protocol");
  design->excludes(designer);
  sub.add_option("--mode", o.mode, "prompt mode of the re-designs (--designer; default full)");
  sub.add_option("--prompts", o.prompts_dir, "folder of the prompt texts (--designer; default: the installed prompts/)");
  sub.add_option("--trials", o.trials, "trials per range (default: the task file's generalisation.trials)");
  sub.add_option("--seed", o.seed, "seed of the parameter draws, the designs' dialogues and the gate's audits (default 1)");
  sub.add_option("--jobs", o.jobs, "trials at once (threads; default 1); results do not depend on it");
  sub.add_option("--out", o.out, "output folder")->required();
  mcv::cli::add_llm_options(sub, a->llm);
  sub.footer(std::string("Per range and trial: the task with that parameter drawn uniformly from its range (written "
                         "as task.yaml in the trial's folder). With --design: that design certified afresh on it "
                         "(trials/<parameter>/<trial>/certificate.json), the certificate checked by the gate, and "
                         "only then executed on the perturbed plant. With --designer: a full synthesis of the "
                         "perturbed task with certification, gate and execution, as `mcverify synthesize --certify` "
                         "(trials/<parameter>/<mode>/<trial>/: transcript.jsonl, design.py, certificate.json). "
                         "Writes results.jsonl, table.md, table.csv and bench.json into --out. Exit 0 when every "
                         "trial ran, whatever its outcome (the table is the result); 2 for bad input; 130 when "
                         "interrupted.\n") +
             mcv::cli::kExitCodesHelp);
  return [a]() -> int {
    mcv::bench::GeneraliseOptions& o = a->o;
    if (o.trials < 0) throw mcv::InputError("--trials: expected a positive number, found " + std::to_string(o.trials));
    if (!a->designer.empty()) {
      o.designer = mcv::bench::DesignerSpec::parse(a->designer);
      if (o.designer->kind == mcv::bench::DesignerSpec::Kind::kLlm) o.designer->llm = mcv::cli::llm_config_from(a->llm);
    }
    const mcv::bench::GeneraliseSummary s = mcv::bench::run_generalise(o);
    std::cout << "bench generalise: " << s.records.size() << " trial(s)"
              << (o.designer ? ", a new design per trial by " + o.designer->text : std::string()) << "\n";
    for (const auto& r : s.rows)
      std::cout << "  " << r.parameter << " in [" << r.lower << ", " << r.upper << "]: certified " << r.certified << "/"
                << r.trials << ", executed " << r.executed << "/" << r.trials << ", succeeded " << r.succeeded << "/"
                << r.trials << (r.original.empty() ? "" : " (original study: " + r.original + ")") << "\n";
    std::cout << "written to " << o.out << "/: results.jsonl, table.md, table.csv, bench.json, trials/\n";
    return 0;
  };
}

mcv::cli::RunFn setup_verifier(CLI::App& sub) {
  auto o = std::make_shared<mcv::bench::VerifierOptions>();
  sub.add_option("--task", o->task_file, "task file (tasks/NAME.yaml)")->required();
  sub.add_option("--design", o->design_file, "design file of a certified design of the task (design.py)")->required();
  sub.add_option("--designs", o->designs, "faulty designs in the population (default 300)");
  sub.add_option("--correct", o->correct, "copies of the correct design, each verified from its own seed (default 30)");
  sub.add_option("--seed", o->seed, "population seed (default 1): faults' sites and the members' sample seeds");
  sub.add_option("--jobs", o->jobs, "members at once (threads; default 1); results do not depend on it");
  sub.add_option("--budget", o->budget, "seconds per obligation and per sandbox run of a member (default 60)");
  sub.add_option("--fresh", o->fresh, "runs of each certified member from fresh states of the initial-state set "
                                      "(default 10; 0: none): the ground truth of the sampled bound");
  sub.add_option("--out", o->out, "output folder")->required();
  sub.footer(std::string("The population: the design with one seeded fault each (the kinds of mcverify's fault "
                         "model in turn), and copies of the design itself. Each member is compiled, verified (every "
                         "obligation, the task's full sample counts, the member's own seed) and executed on the "
                         "simulated plant whatever the verdict. Writes results.jsonl, table.md (which obligations "
                         "refute which fault kinds; each obligation left out; false refutations of correct designs), "
                         "table.csv and bench.json. Exit 0 when every member was evaluated; 2 for bad input; 130 "
                         "when interrupted.\n") +
             mcv::cli::kExitCodesHelp);
  return [o]() -> int {
    const mcv::bench::VerifierSummary s = mcv::bench::run_verifier(*o);
    std::cout << s.table_md << "written to " << o->out << "/: results.jsonl, table.md, table.csv, bench.json\n";
    return 0;
  };
}

mcv::cli::RunFn setup_bench(CLI::App& sub) {
  sub.require_subcommand(1, 1);
  CLI::App* ablation = sub.add_subcommand("ablation", "the ablation table: every task x prompt mode x trial, synthesized, "
                                                      "certified and executed");
  ablation->footer(mcv::cli::kExitCodesHelp);
  mcv::cli::RunFn run_ablation = setup_ablation(*ablation);
  CLI::App* generalise = sub.add_subcommand("generalise", "one certified design over the task's generalisation "
                                                          "ranges: each trial re-certified, gated, then executed");
  generalise->footer(mcv::cli::kExitCodesHelp);
  mcv::cli::RunFn run_generalise = setup_generalise(*generalise);
  CLI::App* verifier = sub.add_subcommand("verifier", "the verifier-ablation table: a seeded population of faulty "
                                                      "and correct designs, verified and executed in the sandbox");
  verifier->footer(mcv::cli::kExitCodesHelp);
  mcv::cli::RunFn run_verifier = setup_verifier(*verifier);
  return [=]() -> int {
    if (ablation->parsed()) return run_ablation();
    if (generalise->parsed()) return run_generalise();
    if (verifier->parsed()) return run_verifier();
    throw mcv::InputError("bench: expected a subcommand (ablation, generalise, verifier)");
  };
}

}  // namespace

MCV_REGISTER_COMMAND("bench", "benchmark harness: the ablation table (tasks x prompt modes x trials), the "
                              "generalisation sweep of a certified design, the verifier-ablation table",
                     setup_bench);
