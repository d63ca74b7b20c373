#pragma once
// The report of `mcverify synthesize`: report.md and report.html from plain data (no dependency on verify/, exec/
// or synth/; the pipeline fills the struct from its certificate, success check, time series and dialogues).
//
// Both renderings carry the same sections in the same order: title, header table (task file, designer, mode,
// toolkit version, created, verdict, exit code), the task description, Obligations (one row per certificate
// obligation with its sampled statistics, every counterexample in full, the sampled sets with their ranges per
// coordinate, the registered obligations that did not run and why, the task's generalisation ranges and whether
// they were exercised, the certificate's hashes and the independent check), Execution (the execution line and the success checks), Plots, Design, Dialogues, What was
// not checked, Files.
//
// Every text from outside (task, design, designer answers, messages) is escaped: in HTML with xml_escape, so an
// answer containing "<script>" stays text; in Markdown '<' becomes "&lt;" outside code blocks, table cells escape
// '\' and '|' and turn line breaks into <br>, and code fences are longer than any backtick run they enclose.
// Null JSON renders as "not available", missing keys are skipped or shown as "-", non-finite numbers print as
// nan / inf, empty plots are skipped and a plot whose series are malformed is replaced by a note saying why.

#include <Eigen/Dense>
#include <complex>
#include <string>
#include <vector>

#include "core/io.h"
#include "reports/svg_plot.h"

namespace mcv::reports {

// One SVG line plot.
struct TimeSeriesPlot {
  std::string title, x_label, y_label;
  std::vector<Series> series;
  std::vector<ReferenceLine> reference_lines;  // labelled dashed horizontal lines; non-finite ones are dropped
  std::vector<ReferenceLine> vertical_lines = {};  // labelled dashed vertical lines (e.g. the settle time)
  bool log_y = false;
  std::string legend_note = {};                // e.g. "20 of 30 samples drawn"
};

// Eigenvalues of one matrix: continuous (stable: Re < 0) or discrete (stable: |z| < 1).
struct EigenvalueSet {
  std::string label;
  Eigen::VectorXcd values;
  bool discrete = false;
  // Discrete only: the eigenvalues on the unit circle that semistability allows (the neutral modes along a
  // manifold of equilibria, from the plant_stability evidence); marked in the zoom near z = 1.
  std::vector<std::complex<double>> neutral = {};
};

// A registered obligation that did not run for this design, and why (not brought by the templates or the task,
// not requested, a mode that fixes the step, ...).
struct ObligationNotRun {
  std::string name, reason;
};

// One generalisation range of the task and whether this run exercised it.
struct GeneralisationRange {
  std::string name;
  double lower = 0.0, upper = 0.0;
  bool exercised = false;
};

// What a dialogue's answers cost: requests, the wall time waiting for them, and the tokens the designer's server
// reported (none for the builtin and replay designers, or servers that send no usage).
struct DesignerCost {
  int requests = 0;         // answers asked for, the summary included
  double seconds = 0.0;     // wall time waiting for them (retries and waits included)
  bool tokens_reported = false, reasoning_reported = false;
  long long prompt_tokens = 0, completion_tokens = 0, reasoning_tokens = 0;
};

// One designer dialogue.
// One answer of a dialogue, as the repair loop saw it (issue 15): what the designer had been told before it,
// which steps its code changed, and what the toolkit concluded. The same record is written into the transcript
// ({"repair_round": {...}}, synth/transcript.h).
struct RepairRound {
  int round = 0;                             // 1-based answer number within its dialogue
  std::vector<std::string> findings_sent;    // the findings this answer replied to: "name status: short text"
                                             // (obligations, success checks, or the error fed back); empty for
                                             // a first answer to an opening without findings
  std::vector<std::string> steps_changed;    // steps whose text differs from the designer's previous answer
  std::vector<std::string> changed_from_accepted;  // steps whose text differs from the last accepted design
  std::string verdict;                       // after this answer: "accepted", "not certified (...)", "rejected: ..."
};

struct DialogueRecord {
  std::string name;                         // "strategy", "data_flow", "parameters"
  int rounds = 0;                           // answers requested (first turn + reflections)
  std::vector<std::string> accepted_steps;
  std::vector<std::string> problems;        // errors fed back in reflection turns, in order; shown in full in HTML
                                            // (inside <details>), the first kMarkdownProblemLines lines in Markdown
  std::string summary;                      // the designer's closing summary
  DesignerCost cost;
  std::vector<RepairRound> repair_rounds;   // one per answer, in order
};

struct SynthesisReport {
  std::string task_name, task_file, task_description;
  std::string designer;          // e.g. "builtin: rule-based offline designer (no LLM)"
  std::string mode;              // "full" | "template" | "hierarchy" | "api"
  std::string version, created;  // toolkit version, ISO 8601 UTC
  std::string verdict;           // one line, e.g. "certified and succeeded" / "refuted: plant_stability"
  int exit_code = 0;
  std::string design_text;       // canonical design text
  // Certificate JSON: {"status", "design_sha256", "task_sha256", "obligations": [{"name", "status", "message",
  // "counterexample"?, "evidence", "settings", "seconds"}], ...}. Sampled statistics are read from every object in
  // "evidence" whose key ends in "statistics" ({"samples", "passed", "beta", "epsilon", ...}), else "samples" and
  // "beta" from "settings". Null when not certified or not run.
  Json certificate;
  Json certificate_check;        // {"ok", "mismatches": [...], "verified": [...]} or null
  Json success;                  // {"status", "checks": [{"name", "passed", "value", "threshold", "detail"}]} or null
  std::string execution;         // e.g. "executed 10 s at 1000 Hz on Simbody: completed"
  std::vector<TimeSeriesPlot> plots;       // task state, task control, torques over time
  std::vector<EigenvalueSet> eigenvalues;  // model closed loop (continuous), plant one-period map (discrete)
  std::vector<TimeSeriesPlot> sampled;     // sampled verification trajectories
  std::vector<DialogueRecord> dialogues;
  std::vector<ObligationNotRun> obligations_not_run;
  std::vector<GeneralisationRange> generalisation;  // the task's ranges; `generalisation_note` says how they were used
  std::string generalisation_note;
  // How the designer's answers were obtained, in plain words (the models the server named, parameters it rejected
  // so that the run was not at the requested temperature, answers cut off by the token limit); shown with the
  // dialogues.
  std::vector<std::string> designer_notes;
  std::vector<std::string> checks_not_run;  // what was not checked, and why
  std::vector<std::string> files;           // files written next to the report (relative names)
};

// Lines of each fed-back problem shown in Markdown (the HTML shows all of them).
constexpr int kMarkdownProblemLines = 20;

// report.md (GitHub-flavoured Markdown; plots are listed by title, they are drawn in report.html).
std::string render_markdown(const SynthesisReport& r);

// report.html: one self-contained file with inline <svg> plots and inline CSS; no scripts, no external resources.
std::string render_html(const SynthesisReport& r);

// Writes dir/report.md and dir/report.html, each atomically (core/io.h write_file_atomic), creating dir and its
// parents. Throws InputError naming the path when the folder cannot be created or a file cannot be written.
void write_synthesis_report(const std::string& dir, const SynthesisReport& r);

// Compact number text: "%.6g" for finite values, "nan", "inf", "-inf" otherwise.
std::string format_number(double v);

// A number rounded for a table cell: 4 significant digits ("%.4g"); non-finite as format_number.
std::string table_number(double v);

}  // namespace mcv::reports
