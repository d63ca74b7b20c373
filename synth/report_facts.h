#pragma once
// What the synthesis report states beyond the certificate itself, derived from the design, the task and the
// certificate: the registered obligations that did not run and why, the task's generalisation ranges and whether
// they were exercised, labels with units for task-state and task-control components, the neutral modes of the
// plant's one-period map, and the plots of task_convergence's own quantity V(t)/V(0).

#include <complex>
#include <string>
#include <vector>

#include "core/io.h"
#include "exec/obligation.h"
#include "exec/task_spec.h"
#include "reports/synthesis_report.h"

namespace mcv::synth {

struct CompiledDesign;

// Every registered obligation that is not among the certificate's obligations (`certificate`: the certificate
// JSON, null when certification did not run), with the reason: --certify not given (`certified_run` false), no
// design to certify (`design` null), or which templates would bring it and which the design uses; `mode` is named
// when it fixed the templates.
std::vector<reports::ObligationNotRun> obligations_not_run(const Json& certificate, bool certified_run,
                                                           const CompiledDesign* design, const exec::TaskSpec& task,
                                                           const std::string& mode);

// The task's generalisation ranges; synthesis runs the nominal scene only, so none is exercised here.
std::vector<reports::GeneralisationRange> generalisation_ranges(const exec::TaskSpec& task);
std::string generalisation_note(const exec::TaskSpec& task);

// Labels of n components: the design's declared names ("y (m)"), else "<symbol>[k] (unit not declared by the
// design)".
std::vector<std::string> component_labels(const std::vector<std::string>& declared, const std::string& symbol,
                                          long n);

// "all 20 of 20 samples drawn" / "20 of 30 samples drawn": `drawn` against the sample count of `obligation` in
// the certificate ("20 sampled trajectories drawn" when it states none).
std::string samples_drawn_note(const Json& certificate, const std::string& obligation, std::size_t drawn);

// The neutral-mode eigenvalues in the certificate's plant_stability evidence (empty when there are none).
std::vector<std::complex<double>> neutral_eigenvalues(const Json& certificate);

// V(z(t)) / V(z(0)) of each recorded task_convergence trajectory, with V from the certificate's task_convergence
// evidence (P, z_eq) and its tolerance as the threshold line; nothing when either is missing.
std::vector<reports::TimeSeriesPlot> convergence_ratio_plots(const Json& certificate,
                                                             const exec::SampledTaskTrajectories& sampled,
                                                             const std::string& drawn_note);

}  // namespace mcv::synth
