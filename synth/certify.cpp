#include "synth/certify.h"

#include <algorithm>
#include <memory>
#include <random>

#include "core/error.h"
#include "core/format.h"
#include "core/interrupt.h"
#include "synth/design.h"
#include "verify/signature.h"

namespace mcv::synth {

using verify::Obligation;
using verify::ObligationStatus;

ObligationStatus CertificationOutcome::status() const {
  if (obligations.empty()) return ObligationStatus::kInconclusive;
  ObligationStatus s = ObligationStatus::kCertified;
  for (const Obligation& o : obligations) s = verify::combine(s, o.status);
  return s;
}

std::string CertificationOutcome::findings() const {
  std::string s;
  for (const Obligation& o : obligations) {
    if (o.status == ObligationStatus::kCertified) continue;
    s += "- " + o.name + ": " + verify::to_string(o.status) + ": " + o.message + "\n";
    if (o.counterexample) {
      const verify::Counterexample& c = *o.counterexample;
      s += "  counterexample: initial state " + format_vector(c.initial_state) + ", time " + format_number(c.time) +
           " s, value " + format_number(c.value) + (c.what.empty() ? "" : ": " + c.what) + "\n";
    }
  }
  return s.empty() ? "none: every obligation is certified\n" : s;
}

Json certificate_extra(const CertificationOutcome& outcome, const exec::TaskSpec& task) {
  const std::string samples =
      outcome.stream == exec::SampleStream::kCertificate
          ? "fresh: every sampled claim's seed is exec::certificate_seed(design_sha256, task_sha256, name), drawn "
            "after the design was fixed; no dialogue used these streams"
          : "dialogue stream: these samples were shown to the designer; no bound of this certificate holds for them";
  Json not_required = Json::array();
  for (const exec::NotRequired& n : outcome.not_required)
    not_required.push_back(Json{{"name", n.name}, {"reason", n.reason}});
  return Json{{"task", task.name},
              {"equilibrium", vector_to_json(outcome.x_eq)},
              {"initial_set", outcome.initial_set},
              {"samples", samples},
              {"obligations_not_required", not_required}};
}

std::vector<std::string> certification_limits() {
  std::vector<std::string> out;
  for (const exec::ObligationProcedure* p : exec::obligation_registry())
    out.push_back(std::string(p->name()) + " claims no more than this: " + p->summary() + ".");
  out.push_back("Sampled claims hold with the stated confidence for i.i.d. uniform states of the stated initial-state "
                "set (a box of plant states about the task's initial state), not for every state of it, and not "
                "outside it.");
  out.push_back("Joint position and velocity limits, self-collision and collisions with the scene are not checked "
                "along trajectories (torque saturation is modelled: the controllers clip at the effort limits).");
  out.push_back("Model errors between the Simbody plant and the real robot (friction, actuator dynamics, delays, "
                "sensor noise) are not modelled.");
  return out;
}

exec::DesignUnderTest design_under_test(const CompiledDesign& d, const CompileContext& context) {
  exec::DesignUnderTest u;
  u.system = d.system;
  u.task_model = d.task_model;
  u.task_controller_template = d.task_controller_template;
  u.tracking_controller_template = d.tracking_controller_template;
  u.task_converter_defs = d.task_converter_defs;
  u.tracking_converter_defs = d.tracking_converter_defs;
  u.sample = context.sample;
  return u;
}

CertificationOutcome certify_design(const CompiledDesign& design, const exec::TaskSpec& task,
                                    const CompileContext& context, const CertifyOptions& options) {
  require(design.system != nullptr, "certify_design: the compiled design has no control system");
  const exec::DesignUnderTest u = design_under_test(design, context);
  exec::CertificationSettings s;
  s.threads = options.threads;
  s.stream = options.stream;
  s.dialogue_seed = options.dialogue_seed;
  s.dialogue_sample_fraction = options.dialogue_sample_fraction;
  s.design_sha256 = verify::canonical_sha256(design.canonical_text);
  s.task_sha256 = task.sha256;
  s.progress = options.progress;
  s.obligation_budget = options.obligation_budget;
  CertificationOutcome out;
  out.stream = options.stream;
  out.not_required = exec::not_required_obligations(u, task);
  std::unique_ptr<exec::CertificationContext> shared;
  std::string failure;
  try {
    {
      // The shared closed loops and the equilibrium search run the design too: the same budget bounds them.
      const ScopedDeadline budget(options.obligation_budget);
      shared = std::make_unique<exec::CertificationContext>(u, task, s);
    }
    out.obligations = exec::certify(*shared);
  } catch (const BudgetExhausted& e) {
    out.too_slow = true;
    failure = std::string("not discharged: ") + e.what() + " (the closed loops and the equilibrium search ran out of " +
              "their budget of " + format_number(options.obligation_budget) + " s): the design is too slow to check";
  } catch (const Error& e) {
    failure = std::string("not discharged: the design failed at run time: ") + e.what();
  }
  if (!failure.empty()) {
    for (const std::string& name : exec::required_obligations(u, task)) {
      const bool done = std::any_of(out.obligations.begin(), out.obligations.end(),
                                    [&](const Obligation& o) { return o.name == name; });
      if (done) continue;
      Obligation ob;
      ob.name = name;
      ob.message = failure;
      out.obligations.push_back(std::move(ob));
    }
    return out;
  }
  exec::CertificationContext& c = *shared;
  out.too_slow = c.budget_exhausted;
  out.x_eq = c.x_eq;
  out.model_eigenvalues = c.model_eigenvalues;
  out.plant_eigenvalues = c.plant_eigenvalues;
  out.sampled = c.sampled_trajectories;
  out.initial_set = c.initial_set_json();
  return out;
}

Json GateReport::to_json() const {
  Json j = check.to_json();
  j["audit_seed"] = audit_seed;
  j["signer"] = signer;
  return j;
}

namespace {

// The design compiled for the task, or the reason it cannot be.
std::optional<CompiledDesign> compile_for(const std::string& design_text, const CompileContext& ctx,
                                          std::string& problem) {
  try {
    return compile_design(Design::from_canonical_text(design_text, "design"), ctx);
  } catch (const Error& e) {
    problem = e.what();
    return std::nullopt;
  }
}

}  // namespace

GateReport check_design_certificate(const Json& certificate, const std::string& where, const std::string& design_text,
                                    const exec::TaskSpec& task, const std::string& task_text,
                                    const GateOptions& options) {
  GateReport report;
  const verify::SignatureCheck sig = verify::check_signature(certificate, options.trusted_key);
  report.signer = sig.message;
  report.check = verify::check_certificate(certificate, where, design_text, task_text);
  std::vector<std::string>& bad = report.check.mismatches;
  if (!sig.ok()) bad.push_back("signature: " + sig.message);
  if (certificate.value("status", Json()) != Json("certified"))
    bad.push_back("status: the certificate's status is " + certificate.value("status", Json()).dump() +
                  ", not \"certified\"");
  const std::vector<Obligation> stored = verify::certificate_obligations(certificate, where);
  // A certificate of another design or task, an unsigned or untrusted one, or one that does not claim
  // certification is refused as it is; otherwise everything is re-derived, so that every disagreement is listed.
  const bool same_texts = certificate.value("design_sha256", "") == verify::canonical_sha256(design_text) &&
                          certificate.value("task_sha256", "") == verify::canonical_sha256(task_text);
  if (!same_texts || !sig.ok() || certificate.value("status", Json()) != Json("certified")) return report;

  const CompileContext ctx = make_compile_context(task);
  std::string problem;
  std::optional<CompiledDesign> compiled = compile_for(design_text, ctx, problem);
  if (!compiled) {
    bad.push_back("the design does not compile: " + problem);
    return report;
  }
  const exec::DesignUnderTest u = design_under_test(*compiled, ctx);
  exec::CertificationSettings s;
  s.threads = options.audit.threads;
  s.stream = exec::SampleStream::kCertificate;
  s.design_sha256 = verify::canonical_sha256(design_text);
  s.task_sha256 = verify::canonical_sha256(task_text);
  s.progress = options.progress;
  exec::CertificationContext c(u, task, s);
  exec::AuditOptions audit = options.audit;
  if (audit.seed == 0) audit.seed = (static_cast<std::uint64_t>(std::random_device{}()) << 32) | std::random_device{}();
  report.audit_seed = audit.seed;
  const exec::Recheck r = exec::check_obligations(c, stored, audit);
  bad.insert(bad.end(), r.mismatches.begin(), r.mismatches.end());
  report.check.verified.insert(report.check.verified.end(), r.verified.begin(), r.verified.end());
  if (report.check.ok()) report.compiled = std::move(compiled);
  return report;
}

}  // namespace mcv::synth
