#include "benchmarks/harness/ablation.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <filesystem>
#include <thread>

#include "benchmarks/harness/pool.h"
#include "benchmarks/harness/results_store.h"
#include "benchmarks/harness/tables.h"
#include "core/error.h"
#include "core/interrupt.h"
#include "core/io.h"
#include "core/suggest.h"
#include "core/version.h"
#include "synth/synthesize.h"

namespace mcv::bench {
namespace {

namespace fs = std::filesystem;

// Another rank failed: this one stops too, with the same exit code (the failing rank printed why).
class PeerFailed : public Error {
 public:
  explicit PeerFailed(int code)
      : Error(static_cast<ExitCode>(code), "another MPI rank stopped with exit code " + std::to_string(code)) {}
};

// Runs `f` on every rank, then agrees on the outcome: when any rank failed, every rank throws (its own error, or
// PeerFailed / Interrupted with the largest code).
template <typename F>
void collective(const Ranks& ranks, F&& f) {
  int code = 0;
  std::exception_ptr error;
  try {
    f();
  } catch (const Interrupted& e) {
    code = e.code(), error = std::current_exception();
  } catch (const Error& e) {
    code = static_cast<int>(e.code()), error = std::current_exception();
  } catch (const std::exception&) {
    code = static_cast<int>(ExitCode::kNumerical), error = std::current_exception();
  }
  const int agreed = ranks.all_max(code);
  if (error) std::rethrow_exception(error);
  if (agreed == kInterruptedExitCode) throw Interrupted("interrupted on another MPI rank");
  if (agreed != 0) throw PeerFailed(agreed);
}

std::vector<std::string> known_task_names(const std::string& dir) {
  std::vector<std::string> names;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec))
    if (e.path().extension() == ".yaml") names.push_back(e.path().stem().string());
  std::sort(names.begin(), names.end());
  return names;
}

void validate(const AblationOptions& o) {
  if (o.tasks.empty()) throw InputError("--tasks: expected at least one task");
  if (o.modes.empty()) throw InputError("--modes: expected at least one mode");
  for (const std::string& m : o.modes) {
    try {
      synth::prompt_mode_from_string(m);
    } catch (const InputError&) {
      throw InputError("--modes: unknown mode \"" + m + "\" (modes: api, hierarchy, template, full)");
    }
  }
  if (o.trials < 1 || o.trials > kMaxTrials)
    throw InputError("--trials: expected 1 to " + std::to_string(kMaxTrials) + ", found " + std::to_string(o.trials));
  if (o.jobs < 1 || o.jobs > 256) throw InputError("--jobs: expected 1 to 256, found " + std::to_string(o.jobs));
  if (o.settings.out.empty()) throw InputError("--out: expected a folder");
}

std::vector<BenchTask> load_tasks(const AblationOptions& o) {
  std::vector<BenchTask> tasks;
  for (const std::string& entry : o.tasks) {
    const std::string file = resolve_task_file(entry, o.tasks_dir);
    BenchTask t{exec::load_task_spec(file), read_text_file(file)};
    for (const BenchTask& other : tasks)
      if (other.spec.name == t.spec.name) throw InputError("--tasks: task \"" + t.spec.name + "\" is given twice");
    tasks.push_back(std::move(t));
  }
  return tasks;
}

std::vector<TrialKey> plan(const std::vector<BenchTask>& tasks, const AblationOptions& o) {
  std::vector<TrialKey> keys;
  for (const BenchTask& t : tasks)
    for (const std::string& m : o.modes)
      for (int i = 0; i < o.trials; ++i) keys.push_back({t.spec.name, m, i});
  return keys;
}

// A record in --out must come from the same designer, seed and task file, or the tables would mix two runs.
void check_consistent(const std::vector<TrialRecord>& records, const std::vector<BenchTask>& tasks,
                      const AblationOptions& o) {
  for (const TrialRecord& r : records) {
    std::string why;
    if (r.designer != o.settings.designer.text) why = "designer " + r.designer;
    else if (r.seed != trial_seed(o.seed, r.key)) why = "another --seed";
    for (const BenchTask& t : tasks)
      if (t.spec.name == r.key.task && t.spec.sha256 != r.task_sha256) why = "another version of the task file";
    if (!why.empty())
      throw InputError("--out " + o.settings.out + ": trial " + r.key.id() + " there was run with " + why +
                       "; resuming would mix two runs (give another --out, or remove that folder)");
  }
}

bool has_record(const std::vector<TrialRecord>& records, const TrialKey& key) {
  return std::any_of(records.begin(), records.end(),
                     [&](const TrialRecord& r) { return r.key == key && r.error.empty(); });
}

const BenchTask& task_of(const std::vector<BenchTask>& tasks, const std::string& name) {
  return *std::find_if(tasks.begin(), tasks.end(), [&](const BenchTask& t) { return t.spec.name == name; });
}

std::string eta_text(double seconds) {
  const int s = static_cast<int>(seconds + 0.5);
  return std::to_string(s / 60) + " min " + std::to_string(s % 60) + " s";
}

// A progress line (trials done of `total`, time left), rewritten every second until destroyed.
class ProgressLine {
 public:
  ProgressLine(const std::function<void(const std::string&)>& emit, std::size_t total, const std::atomic<int>& done)
      : start_(std::chrono::steady_clock::now()) {
    if (!emit) return;
    thread_ = std::thread([this, emit, total, &done] {
      while (!finished_) {
        const int d = done;
        const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
        emit(std::to_string(d) + "/" + std::to_string(total) + " trials of this process done" +
             (d > 0 ? ", about " + eta_text(elapsed / d * static_cast<double>(total - static_cast<std::size_t>(d))) +
                          " left"
                    : ""));
        for (int t = 0; t < 10 && !finished_; ++t) std::this_thread::sleep_for(std::chrono::milliseconds(100));
      }
    });
  }
  ~ProgressLine() {
    finished_ = true;
    if (thread_.joinable()) thread_.join();
  }

 private:
  std::chrono::steady_clock::time_point start_;
  std::atomic<bool> finished_{false};
  std::thread thread_;
};

// Runs `mine` on o.jobs threads, appending each record as it completes.
void run_share(const std::vector<TrialKey>& mine, const std::vector<BenchTask>& tasks, const AblationOptions& o,
               PartWriter& part, int& ran) {
  std::atomic<int> done{0};
  TrialSettings settings = o.settings;
  if (o.jobs > 1 && settings.certify_threads == 0) settings.certify_threads = 1;
  const ProgressLine progress(o.progress, mine.size(), done);
  try {
    run_pool(mine.size(), o.jobs, [&](std::size_t i) {
      const TrialKey& k = mine[i];
      part.append(run_trial(task_of(tasks, k.task), k, trial_seed(o.seed, k), settings));
      ++done;
    }, "the benchmark, between trials");
  } catch (...) {
    ran = done;
    throw;
  }
  ran = done;
}

Json manifest(const std::vector<BenchTask>& tasks, const AblationOptions& o) {
  Json t = Json::object();
  for (const BenchTask& x : tasks) t[x.spec.name] = x.spec.sha256;
  return Json{{"kind", "ablation"},         {"designer", o.settings.designer.text},
              {"seed", o.seed},             {"trials", o.trials},
              {"modes", o.modes},           {"tasks", t},
              {"version", kVersion},        {"max_reflections", o.settings.max_reflections},
              {"max_parameter_rounds", o.settings.max_parameter_rounds},
              {"designer_is_fault_model", o.settings.designer.kind == DesignerSpec::Kind::kFaulty}};
}

// Plan order first, then records of earlier runs outside this plan (by id).
std::vector<TrialRecord> ordered(std::vector<TrialRecord> records, const std::vector<TrialKey>& keys) {
  std::vector<TrialRecord> out;
  for (const TrialKey& k : keys)
    for (auto it = records.begin(); it != records.end(); ++it)
      if (it->key == k) {
        out.push_back(std::move(*it));
        records.erase(it);
        break;
      }
  std::sort(records.begin(), records.end(),
            [](const TrialRecord& a, const TrialRecord& b) { return a.key.id() < b.key.id(); });
  for (TrialRecord& r : records) out.push_back(std::move(r));
  return out;
}

void write_outputs(const std::vector<TrialRecord>& records, const Json& m, const std::string& out) {
  write_results(out, records);
  const std::vector<AblationRow> rows = aggregate(records);
  const std::vector<FaultRow> faults = aggregate_faults(records);
  write_file_atomic(out + "/table.md", ablation_markdown(rows, m, faults));
  write_file_atomic(out + "/table.csv", ablation_csv(rows));
  write_file_atomic(out + "/index.html", ablation_html(rows, m, faults));
  write_file_atomic(out + "/bench.json", m.dump(2) + "\n");
}

}  // namespace

std::string resolve_task_file(const std::string& entry, const std::string& tasks_dir) {
  const bool is_path = entry.find('/') != std::string::npos ||
                       (entry.size() > 5 && entry.compare(entry.size() - 5, 5, ".yaml") == 0);
  const std::string file = is_path ? entry : tasks_dir + "/" + entry + ".yaml";
  if (fs::is_regular_file(file)) return file;
  if (is_path) throw InputError("--tasks: no task file " + file);
  const std::vector<std::string> known = known_task_names(tasks_dir);
  const std::string hint = did_you_mean(entry, known);
  throw InputError("--tasks: unknown task \"" + entry + "\" (no " + file + ")" + (hint.empty() ? "" : "; " + hint) +
                   " (known in " + tasks_dir + "/: " + (known.empty() ? std::string("none") : join_names(known)) + ")");
}

AblationSummary run_ablation(const AblationOptions& o, const Ranks& ranks) {
  AblationSummary summary;
  std::vector<BenchTask> tasks;
  std::vector<TrialKey> keys, mine;
  collective(ranks, [&] {
    validate(o);
    tasks = load_tasks(o);
    keys = plan(tasks, o);
    std::error_code ec;
    fs::create_directories(o.settings.out, ec);
    if (!fs::is_directory(o.settings.out)) throw InputError("--out " + o.settings.out + ": cannot create the folder");
    const std::vector<TrialRecord> existing = read_records(o.settings.out);
    check_consistent(existing, tasks, o);
    std::vector<TrialKey> pending;
    for (const TrialKey& k : keys) {
      if (has_record(existing, k)) ++summary.skipped;
      else pending.push_back(k);
    }
    for (std::size_t i = 0; i < pending.size(); ++i)
      if (static_cast<int>(i % static_cast<std::size_t>(ranks.size())) == ranks.rank()) mine.push_back(pending[i]);
  });
  summary.planned = static_cast<int>(keys.size());
  collective(ranks, [&] {
    PartWriter part(o.settings.out, ranks.rank());
    run_share(mine, tasks, o, part, summary.ran);
  });
  collective(ranks, [&] {
    if (ranks.rank() != 0) return;
    summary.records = ordered(read_records(o.settings.out), keys);
    write_outputs(summary.records, manifest(tasks, o), o.settings.out);
  });
  return summary;
}

}  // namespace mcv::bench
