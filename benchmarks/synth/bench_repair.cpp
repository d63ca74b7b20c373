// The repair loop over a seeded population of faulty designs (issue 15): every fault kind of synth/faults.h,
// each with seeds 0..N-1 (the seed picks the fault's site), played by the repairing FaultyDesigner over the
// builtin designer's answers; per family: the fraction that ends certified and succeeded, and the rounds it
// took: the findings sent to the designer (refused answers' problems and parameter-dialogue openings that
// carried findings, summed over the dialogues: mean, max), and the answers beyond each dialogue's first.
// Usage: bench_repair [--task FILE] [--seeds N] [--obligation-budget S] [--kinds NAME,NAME,...]
// Prints a Markdown table (benchmarks/RESULTS.md, "Repair loop").

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <map>
#include <string>

#include "core/error.h"
#include "core/io.h"
#include "exec/task_spec.h"
#include "synth/builtin_designer.h"
#include "synth/faults.h"
#include "synth/synthesize.h"

namespace {

struct Tally {
  int runs = 0, repaired = 0, rounds_sum = 0, rounds_max = 0, reflections_sum = 0;
  double seconds = 0.0;
};

}  // namespace

int main(int argc, char** argv) {
  using namespace mcv;
  std::string task_file = "tests/synth/data/balance_quick.yaml";
  int seeds = 2;
  double obligation_budget = 120.0;
  std::string kinds;  // comma-separated; empty: every kind
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    if (a == "--task") task_file = argv[i + 1];
    else if (a == "--seeds") seeds = std::atoi(argv[i + 1]);
    else if (a == "--obligation-budget") obligation_budget = std::atof(argv[i + 1]);
    else if (a == "--kinds") kinds = "," + std::string(argv[i + 1]) + ",";
    else {
      std::cerr << "bench_repair: unknown option " << a << "\n";
      return 2;
    }
  }
  try {
    const exec::TaskSpec task = exec::load_task_spec(task_file);
    const std::string text = read_text_file(task_file);
    std::map<std::string, Tally> by_family;
    for (const synth::FaultKind& kind : synth::fault_kinds()) {
      if (!kinds.empty() && kinds.find("," + kind.name + ",") == std::string::npos) continue;
      for (int seed = 0; seed < seeds; ++seed) {
        synth::BuiltinDesigner builtin;
        synth::FaultyDesigner faulty(builtin, kind, static_cast<std::uint64_t>(seed),
                                     synth::FaultyDesigner::Mode::kRepairing);
        synth::SynthesisOptions o;
        o.certify_options.threads = 1;
        o.obligation_budget = obligation_budget;
        const auto t0 = std::chrono::steady_clock::now();
        const synth::SynthesisResult r = synth::synthesize(task, text, faulty, o);
        const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        int rounds = 0, reflections = 0;
        for (const auto& d : r.dialogues) {
          rounds += static_cast<int>(d.problems.size());
          reflections += d.rounds - 1;
        }
        Tally& t = by_family[kind.family];
        ++t.runs;
        t.repaired += r.exit_code == 0 ? 1 : 0;
        t.rounds_sum += rounds;
        t.rounds_max = std::max(t.rounds_max, rounds);
        t.reflections_sum += reflections;
        t.seconds += s;
        std::cerr << kind.name << " seed " << seed << ": exit " << r.exit_code << ", " << rounds
                  << " finding round(s), " << reflections << " reflection(s), " << s << " s: " << r.verdict << "\n";
      }
    }
    std::cout << "| family | runs | repaired | finding rounds (mean) | (max) | reflections (mean) | mean seconds |\n"
              << "|---|---:|---:|---:|---:|---:|---:|\n";
    for (const std::string& f : synth::fault_families()) {
      const Tally& t = by_family[f];
      if (t.runs == 0) continue;
      char line[256];
      std::snprintf(line, sizeof line, "| %s | %d | %d/%d | %.2f | %d | %.2f | %.0f |\n", f.c_str(), t.runs,
                    t.repaired, t.runs, static_cast<double>(t.rounds_sum) / t.runs, t.rounds_max,
                    static_cast<double>(t.reflections_sum) / t.runs, t.seconds / t.runs);
      std::cout << line;
    }
  } catch (const Error& e) {
    std::cerr << "bench_repair: " << e.what() << "\n";
    return static_cast<int>(e.code());
  }
  return 0;
}
