#include "synth/report_facts.h"

#include <algorithm>
#include <cmath>

#include "controllers/template.h"
#include "core/format.h"
#include "synth/design_compiler.h"

namespace mcv::synth {
namespace {

// The certificate's obligation object named `name`, or null.
const Json* certificate_obligation(const Json& certificate, const std::string& name) {
  if (!certificate.is_object() || !certificate.contains("obligations") || !certificate["obligations"].is_array())
    return nullptr;
  for (const Json& ob : certificate["obligations"])
    if (ob.is_object() && ob.value("name", std::string()) == name) return &ob;
  return nullptr;
}

}  // namespace

std::vector<reports::ObligationNotRun> obligations_not_run(const Json& certificate, bool certified_run,
                                                           const CompiledDesign* design, const exec::TaskSpec& task,
                                                           const std::string& mode) {
  std::vector<reports::ObligationNotRun> out;
  if (certified_run && design && certificate.is_object()) {
    exec::DesignUnderTest u;
    u.task_model = design->task_model;
    u.task_controller_template = design->task_controller_template;
    u.tracking_controller_template = design->tracking_controller_template;
    for (const exec::NotRequired& n : exec::not_required_obligations(u, task)) {
      if (certificate_obligation(certificate, n.name)) continue;
      std::string why = n.reason;
      if (mode != "full") why += "; the " + mode + " prompt mode fixes the task model and task controller";
      out.push_back({n.name, why});
    }
    return out;
  }
  const std::string why = !certified_run ? "--certify was not given: no obligation was checked"
                          : !design      ? "the final design does not compile: nothing was certified"
                                         : "no certificate was produced";
  for (const exec::ObligationProcedure* p : exec::obligation_registry()) out.push_back({p->name(), why});
  return out;
}

std::vector<reports::GeneralisationRange> generalisation_ranges(const exec::TaskSpec& task) {
  std::vector<reports::GeneralisationRange> out;
  for (const auto& g : task.generalisation) out.push_back({g.parameter, g.lower, g.upper, false});
  return out;
}

std::string generalisation_note(const exec::TaskSpec& task) {
  if (task.generalisation.empty()) return "The task declares no generalisation ranges.";
  return "Synthesis certifies and runs the nominal scene of " + task.source +
         " only: none of its generalisation ranges was exercised (" + std::to_string(task.generalisation_trials) +
         " trials per range are declared for the benchmark harness). Sampled claims cover the initial-state set "
         "stated above, not these ranges.";
}

std::vector<std::string> component_labels(const std::vector<std::string>& declared, const std::string& symbol,
                                          long n) {
  std::vector<std::string> out;
  for (long k = 0; k < n; ++k)
    out.push_back(static_cast<long>(declared.size()) == n
                      ? declared[static_cast<std::size_t>(k)]
                      : symbol + "[" + std::to_string(k) + "] (unit not declared by the design)");
  return out;
}

std::string samples_drawn_note(const Json& certificate, const std::string& obligation, std::size_t drawn) {
  const Json* ob = certificate_obligation(certificate, obligation);
  const Json* settings = ob && ob->contains("settings") ? &(*ob)["settings"] : nullptr;
  if (!settings || !settings->contains("samples") || !(*settings)["samples"].is_number_integer())
    return std::to_string(drawn) + " sampled trajectories drawn";
  const long total = (*settings)["samples"].get<long>();
  return (static_cast<long>(drawn) == total ? "all " : "") + std::to_string(drawn) + " of " + std::to_string(total) +
         " samples drawn";
}

std::vector<std::complex<double>> neutral_eigenvalues(const Json& certificate) {
  std::vector<std::complex<double>> out;
  const Json* ob = certificate_obligation(certificate, "plant_stability");
  if (!ob || !ob->contains("evidence") || !(*ob)["evidence"].is_object()) return out;
  const Json& ev = (*ob)["evidence"];
  if (!ev.contains("neutral_modes") || !ev["neutral_modes"].is_array()) return out;
  for (const Json& m : ev["neutral_modes"]) {
    if (!m.is_object() || !m.contains("eigenvalue")) continue;
    const Json& e = m["eigenvalue"];
    if (e.is_array() && e.size() == 2 && e[0].is_number() && e[1].is_number())
      out.emplace_back(e[0].get<double>(), e[1].get<double>());
  }
  return out;
}

std::vector<reports::TimeSeriesPlot> convergence_ratio_plots(const Json& certificate,
                                                             const exec::SampledTaskTrajectories& sampled,
                                                             const std::string& drawn_note) {
  const Json* ob = certificate_obligation(certificate, "task_convergence");
  if (!ob || sampled.states.empty()) return {};
  Eigen::MatrixXd P;
  Eigen::VectorXd z_eq;
  double tolerance = NAN;
  try {
    P = matrix_from_json(ob->at("evidence").at("P"), "task_convergence.evidence.P");
    z_eq = vector_from_json(ob->at("evidence").at("z_eq"), "task_convergence.evidence.z_eq");
    tolerance = ob->at("settings").at("tolerance").get<double>();
  } catch (const std::exception&) {
    return {};  // a certificate without them (refuted before sampling): nothing to plot
  }
  if (P.rows() != z_eq.size() || P.cols() != z_eq.size()) return {};
  reports::TimeSeriesPlot plot;
  plot.title = "task_convergence samples: V(z(t)) / V(z(0)), V(z) = (z - z_eq)' P (z - z_eq)";
  plot.x_label = "time (s)";
  plot.y_label = "V(z(t)) / V(z(0)) (log scale)";
  plot.log_y = true;
  plot.legend_note = drawn_note;
  plot.reference_lines.push_back({tolerance, "threshold at the horizon: " + format_number(tolerance)});
  for (std::size_t i = 0; i < sampled.states.size(); ++i) {
    const Eigen::MatrixXd& Z = sampled.states[i];
    if (Z.rows() != z_eq.size() || Z.cols() == 0) continue;
    const Eigen::VectorXd d0 = Z.col(0) - z_eq;
    const double v0 = d0.dot(P * d0);
    reports::Series s{sampled.labels[i], sampled.times, {}};
    for (Eigen::Index k = 0; k < Z.cols(); ++k) {
      const Eigen::VectorXd d = Z.col(k) - z_eq;
      s.y.push_back(v0 > 0 ? d.dot(P * d) / v0 : NAN);
    }
    plot.series.push_back(std::move(s));
  }
  return {plot};
}

}  // namespace mcv::synth
