#pragma once
// The synthesis pipeline (ARCHITECTURE.md "The data, end to end"; issue 5): three dialogues with a designer, the
// design compiled after every accepted answer, the verifier's obligations, the gate, and execution on Simbody.
//
//   strategy    opening (task, measurements, catalogue) -> blocks task_model, tracking_model, task_controller,
//               tracking_controller -> check_strategy -> reflection rounds fed by parse, shape and construction
//               errors -> summary.
//   data_flow   opening (summary, current design, measurements, catalogue of the chosen controllers' ports) ->
//               task_converter, tracking_converter (functions named replace theirs) -> compile_design ->
//               reflection rounds -> summary.
//   parameters  the design is evaluated first: certify_design (every obligation) and a simulation rollout from
//               the task's initial state on the simulated plant (the verifier's sandbox, never a robot), whose
//               metric time series and success checks, with the verifier's findings (refuted obligations and their
//               counterexamples), open the dialogue -> blocks metrics, task_model, task_controller,
//               tracking_controller -> compile, evaluate -> reflection rounds carrying the new errors,
//               counterexamples and time series (counterexample-guided) until the design is certified and the
//               rollout succeeds, or the rounds are spent -> summary.
// A dialogue whose answers are never accepted keeps the last accepted design (the design is always executable:
// it starts blank), and the next dialogue starts from it.
//
// Then the final design is certified again on fresh samples (the certificate's stream, exec/obligation.h), and
// the gate checks that certificate by re-deriving it (check_design_certificate, synth/certify.h); only a
// certified design whose certificate checks is
// executed (exec::run on a fresh plant, the task's duration and control rate) and its success criterion
// evaluated. Without `certify`, nothing is verified and nothing executes.
//
// Prompt modes (ablation study): kFull (hierarchy and templates), kTemplate (templates without the hierarchy: no
// task model or task controller, one tracking controller template fed by converters), kHierarchy (the hierarchy
// without templates: both levels written as code in the tracking converter of a fixed IdentityController, no robot
// model available), kApi (neither: joint torques computed directly from the measurements in that converter). Each
// mode fixes the steps outside its reach, asks only for the others ({{steps}} of the openings) and appends its
// prompts/mode_<mode>.md to the system message; hierarchy and api differ only in that text.

#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "exec/executor.h"
#include "exec/success.h"
#include "exec/task_spec.h"
#include "reports/synthesis_report.h"
#include "synth/certify.h"
#include "synth/chat.h"
#include "synth/design.h"
#include "synth/design_compiler.h"
#include "verify/certificate.h"

namespace mcv::synth {

class TranscriptWriter;  // synth/transcript.h

enum class PromptMode { kApi, kHierarchy, kTemplate, kFull };
const char* to_string(PromptMode m);  // "api", "hierarchy", "template", "full"
// Throws InputError naming the valid modes.
PromptMode prompt_mode_from_string(const std::string& s);

// Defaults of the budgets (s): generous for tasks/*.yaml's full sample counts on one core.
inline constexpr double kDefaultTimeBudget = 3600.0;
inline constexpr double kDefaultObligationBudget = 600.0;

struct SynthesisOptions {
  PromptMode mode = PromptMode::kFull;
  bool certify = true;
  int max_reflections = 3;       // reflection rounds of the strategy and data-flow dialogues
  int max_parameter_rounds = 4;  // evaluated answers of the parameter dialogue (opening + reflections)
  std::string prompts_dir;       // empty: default_prompts_dir()
  CertifyOptions certify_options;  // stream and seed of the dialogue's evaluations (the certificate's are fresh)
  GateOptions gate;                // the gate's checker (trusted key, audit)
  double metric_interval = 0.25;  // s between metric samples shown to the designer
  std::string designer_description;  // for reports (ChatSource::describe() when empty)
  // Time budgets (issue 15; core/interrupt.h ScopedDeadline). time_budget bounds the whole synthesis (dialogues,
  // evaluations, certificate, gate, execution): past it the run ends with exit 3 and says where it stopped.
  // obligation_budget bounds each obligation's discharge and each simulation rollout: past it the obligation is
  // inconclusive with the reason and the designer is told that the design is too slow to check. 0: no limit.
  double time_budget = kDefaultTimeBudget;
  double obligation_budget = kDefaultObligationBudget;
  // When set, one repair-round record per answer is appended to it (synth/transcript.h); may be null.
  TranscriptWriter* transcript = nullptr;
  // Progress lines ("strategy: answer 1", "certifying: obligation task_convergence", ...); may be empty.
  std::function<void(const std::string&)> progress;
};

// One evaluation of a candidate design in the parameter dialogue (or of the final design).
struct Evaluation {
  CertificationOutcome certification;
  exec::RunResult rollout;
  exec::SuccessReport success;
  std::string metrics_text;  // what the designer is shown: success checks and metric time series
};

struct SynthesisResult {
  Design design;                          // the final design
  std::string design_text;                // its canonical text
  std::optional<CompiledDesign> compiled; // empty when the final design does not compile
  std::optional<Evaluation> evaluation;   // the final design's certification and rollout (with certify)
  std::optional<verify::Certificate> certificate;
  std::optional<verify::CertificateCheck> certificate_check;
  std::optional<GateReport> gate_report;  // the re-deriving checker's report (audit seed, signer)
  bool gate_open = false;                 // certified and the certificate checks
  std::optional<exec::RunResult> run;     // the gated execution
  std::optional<exec::SuccessReport> success;
  std::vector<reports::DialogueRecord> dialogues;
  std::string designer;                   // ChatSource::describe()
  std::vector<std::string> service_notes; // ChatSource::service_notes() after the dialogues
  std::string verdict;                    // one line
  int exit_code = 1;                      // 0 only when certified and successful
};

// Runs the pipeline for `task` (task_text: the task file's text, hashed into the certificate) with `source`
// answering every dialogue. Throws ServiceError when the source fails (network, replay divergence) and
// InputError for unusable prompts or task; everything the designer gets wrong ends in the result.
SynthesisResult synthesize(const exec::TaskSpec& task, const std::string& task_text, ChatSource& source,
                           const SynthesisOptions& options = {});

// The report of a synthesis (plots from the gated run or, when the gate stayed closed, nothing executed).
reports::SynthesisReport make_report(const exec::TaskSpec& task, const SynthesisResult& result,
                                     const SynthesisOptions& options);

// What every designer is told about the task (issue 15): its description, the scene's attributes, the initial
// state and the success criterion in words, and the template queries with their values at the start.
std::string task_in_words(const exec::TaskSpec& task, const CompileContext& context);

// Text shown to designers: measurement names with shapes and sample values; the metric/time-series summary of a
// run.
std::string measurements_text(const CompileContext& context);
std::string evaluation_text(const exec::RunResult& run, const exec::SuccessReport& success,
                            const CompiledDesign& design, const exec::TaskSpec& task, double metric_interval);

}  // namespace mcv::synth
