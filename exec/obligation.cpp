#include "exec/obligation.h"

#include <algorithm>
#include <cmath>

#include "controllers/linear_controllers.h"
#include "controllers/template.h"
#include "core/error.h"
#include "core/format.h"
#include "core/hash.h"
#include "core/interrupt.h"
#include "exec/plant_closed_loop.h"
#include "exec/success.h"
#include "exec/task_run.h"
#include "verify/linearize.h"

namespace mcv::exec {

const char* to_string(SampleStream s) { return s == SampleStream::kDialogue ? "dialogue" : "certificate"; }

std::uint64_t certificate_seed(const std::string& design_sha256, const std::string& task_sha256,
                               const std::string& name) {
  const std::string hex =
      sha256_hex("mcverify certificate samples\n" + design_sha256 + "\n" + task_sha256 + "\n" + name);
  return std::stoull(hex.substr(0, 16), nullptr, 16);
}

std::uint64_t dialogue_seed(std::uint64_t seed, const std::string& name) {
  std::uint64_t h = 1469598103934665603ull;  // FNV-1a of the name, mixed with the dialogue seed
  for (const char c : name) h = (h ^ static_cast<unsigned char>(c)) * 1099511628211ull;
  return mix_seed(seed, h);
}

// ---- StateProbe -------------------------------------------------------------------------------------------------

StateProbe::StateProbe(std::shared_ptr<const ControlSystem> system, const models::PlantSpec& spec)
    : system_(std::move(system)), plant_(spec), ws_(system_->make_workspace()), state_(system_->initial_state()) {}

void StateProbe::measure_at(const double* x) {
  const int nq = plant_.nq();
  plant_.set_state(Eigen::Map<const Eigen::VectorXd>(x, nq), Eigen::Map<const Eigen::VectorXd>(x + nq, nq));
  plant_.measurements(y_);
}

ControlStep StateProbe::step_at(const double* x) {
  measure_at(x);
  return system_->step(y_, state_, ws_);
}

ControlSystem::ConverterOutputs StateProbe::converter_outputs_at(const double* x) {
  measure_at(x);
  return system_->converter_outputs(y_, state_, ws_);
}

// ---- CertificationContext ---------------------------------------------------------------------------------------

namespace {

TaskLoop make_task_loop(const DesignUnderTest& design, const Eigen::VectorXd& z_eq) {
  TaskLoop t;
  const auto* lin = std::get_if<controllers::LinearModel>(&design.task_model);
  const controllers::Controller* c = design.system->task_controller();
  if (!lin) {
    t.problem = "the task model is not a linear model (" + controllers::model_kind(design.task_model) + ")";
    return t;
  }
  if (!c) {
    t.problem = "there is no task controller";
    return t;
  }
  const auto in = c->input_ports();
  const auto out = c->output_ports();
  if (in.size() != 1 || out.size() != 1 || in[0].size != lin->n_states() || out[0].size != lin->n_inputs()) {
    t.problem = "the task controller " + c->info().name +
                " does not map the task model's state to its input through one port each";
    return t;
  }
  if (c->initial_state().size() != 0) {
    t.problem = "the task controller " + c->info().name + " has internal state";
    return t;
  }
  if (z_eq.size() != lin->n_states()) {
    t.problem = "the task converter yields " + std::to_string(z_eq.size()) + " task states, the task model has " +
                std::to_string(lin->n_states());
    return t;
  }
  t.model = *lin;
  t.z_eq = z_eq;
  auto ws = c->make_workspace();
  const Eigen::VectorXd none;
  auto u_of = [&](const double* z, double* u) {
    controllers::PortValues inputs;
    inputs[in[0].name] = Eigen::Map<const Eigen::VectorXd>(z, lin->n_states());
    const auto r = c->compute(design.sample, inputs, none, ws.get());
    const Eigen::VectorXd& v = r.outputs.at(out[0].name);
    std::copy(v.data(), v.data() + v.size(), u);
  };
  t.u_eq.resize(lin->n_inputs());
  u_of(z_eq.data(), t.u_eq.data());
  t.K = verify::central_difference_jacobian(u_of, lin->n_inputs(), z_eq);
  return t;
}

// Why a converged equilibrium search result x is no equilibrium near the reference state x_ref ("" when it is):
// a joint outside its position limits, or more than half a turn from the reference (continuous joints).
std::string far_from_reference(const models::Plant& plant, const Eigen::VectorXd& x_ref, const Eigen::VectorXd& x) {
  constexpr double kLimitSlack = 0.05;  // rad or m beyond a position limit still taken as at the limit
  for (const models::JointInfo& j : plant.joints()) {
    const double q = x[j.index];
    if (q < j.lower - kLimitSlack || q > j.upper + kLimitSlack || std::abs(q - x_ref[j.index]) > M_PI)
      return "the search ended at " + j.name + " = " + format_number(q) + ", outside its limits or more than pi "
             "from the reference " + format_number(x_ref[j.index]) + ": not an equilibrium near the reference";
  }
  return "";
}

}  // namespace

CertificationContext::CertificationContext(const DesignUnderTest& d, const TaskSpec& t, CertificationSettings s)
    : design(d), task(t), settings(std::move(s)), spec(t.plant_spec()), period(t.control_period()) {
  require(design.system != nullptr, "certification: the design has no control system");
  probe_ = std::make_unique<StateProbe>(design.system, spec);
  const models::Plant& plant = probe_->plant();
  nq = plant.nq();
  n = 2 * nq;
  n_arm = plant.n_arm();
  models::Plant initial(spec);
  task.apply_initial_state(initial);
  x_init = plant_loop_state(initial.q());
  task.initial_box(plant, set_lower, set_upper);
  initial_set = verify::make_box(set_lower, set_upper);
  const Eigen::Index k = static_cast<Eigen::Index>(task.uncertainty.size());
  Eigen::VectorXd run_lower(n + k), run_upper(n + k);
  run_lower << set_lower, Eigen::VectorXd::Zero(k);
  run_upper << set_upper, Eigen::VectorXd::Zero(k);
  for (Eigen::Index i = 0; i < k; ++i) {
    run_lower[n + i] = task.uncertainty[static_cast<std::size_t>(i)].lower;
    run_upper[n + i] = task.uncertainty[static_cast<std::size_t>(i)].upper;
  }
  run_set = verify::make_box(run_lower, run_upper);
  x_init_run.resize(n + k);
  x_init_run << x_init, task.scene_values();
  try {
    PlantLoopOptions lo;
    lo.control_period = period;
    sampled = make_plant_closed_loop(design.system, spec, lo);
    lo.time_model = verify::TimeModel::kDiscrete;
    discrete = make_plant_closed_loop(design.system, spec, lo);
  } catch (const Error& e) {
    loop_problem = e.what();
  }
  // The reference state: the initial arm configuration with every object joint at 0, at rest, refined on the
  // sampled-data loop (a redundant arm's equilibrium is where its controller holds it).
  Eigen::VectorXd q_ref = initial.q();
  q_ref.tail(nq - n_arm).setZero();
  x_eq = plant_loop_state(q_ref);
  if (sampled) {
    verify::EquilibriumResult r;
    try {
      r = verify::find_equilibrium(*sampled, x_eq, verify::EquilibriumOptions{1e-9, 50, 30});
    } catch (const Error& e) {  // the design's own run-time failure: a finding, never an abort (issue 15)
      r.status = verify::EquilibriumStatus::kNotConverged;
      r.message = "the control system fails during the search, started at the reference state " +
                  format_vector(x_eq) + ": " + e.what();
    }
    const std::string far = r.status == verify::EquilibriumStatus::kConverged ? far_from_reference(plant, x_eq, r.x) : "";
    if (r.status == verify::EquilibriumStatus::kConverged && far.empty()) {
      x_eq = r.x;
    } else {
      equilibrium_problem = "no equilibrium of the plant loop near the task's reference state (" +
                            (far.empty() ? r.message : far) + ")";
    }
  }
  try {
    task_loop = make_task_loop(design, task_state_at(x_eq));
  } catch (const Error& e) {
    task_loop.problem = std::string("the control system fails at the equilibrium: ") + e.what();
  }
  if (task_loop.problem.empty())
    model_eigenvalues = (task_loop.model.A + task_loop.model.B * task_loop.K).eigenvalues();
}

ObligationSettings CertificationContext::settings_of(const ObligationProcedure& procedure) const {
  const auto it = task.obligations.find(procedure.name());
  return it != task.obligations.end() ? it->second : procedure.defaults(task);
}

verify::SamplingSettings CertificationContext::sampling_of(const ObligationProcedure& procedure) const {
  const ObligationSettings t = settings_of(procedure);
  verify::SamplingSettings s;
  s.samples = static_cast<std::size_t>(t.samples);
  if (settings.stream == SampleStream::kDialogue && settings.dialogue_sample_fraction < 1.0)
    s.samples = std::min(s.samples, std::max<std::size_t>(kMinDialogueSamples, static_cast<std::size_t>(std::ceil(
                                                                 settings.dialogue_sample_fraction * s.samples))));
  s.beta = 1.0 - t.confidence;
  s.threads = settings.threads;
  s.seed = settings.stream == SampleStream::kCertificate
               ? certificate_seed(settings.design_sha256, settings.task_sha256, procedure.sample_stream())
               : dialogue_seed(settings.dialogue_seed, procedure.sample_stream());
  return s;
}

Json CertificationContext::initial_set_json() const {
  Json coords = Json::array();
  const models::Plant& p = probe_->plant();
  for (const models::JointInfo& j : p.joints()) coords.push_back(j.name);
  for (const models::JointInfo& j : p.joints()) coords.push_back(j.name + "_rate");
  return Json{{"kind", "box of plant states [q; qdot], uniform"},
              {"coordinates", coords},
              {"lower", vector_to_json(set_lower)},
              {"upper", vector_to_json(set_upper)}};
}

Json CertificationContext::run_set_json() const {
  if (task.uncertainty.empty()) return initial_set_json();
  Json j = initial_set_json();
  j["kind"] = "box of plant states [q; qdot] and uncertain scene values, uniform";
  const Eigen::Index k = static_cast<Eigen::Index>(task.uncertainty.size());
  Eigen::VectorXd lower(k), upper(k);
  for (Eigen::Index i = 0; i < k; ++i) {
    const GeneralisationRange& u = task.uncertainty[static_cast<std::size_t>(i)];
    j["coordinates"].push_back("scene." + u.parameter);
    lower[i] = u.lower;
    upper[i] = u.upper;
  }
  for (Eigen::Index i = 0; i < k; ++i) {
    j["lower"].push_back(lower[i]);
    j["upper"].push_back(upper[i]);
  }
  return j;
}

std::shared_ptr<const TaskSpec> CertificationContext::task_of(const Eigen::VectorXd& x) const {
  const std::shared_ptr<const TaskSpec> own(std::shared_ptr<const TaskSpec>(), &task);  // not owned
  if (x.size() <= n) return own;
  const Eigen::VectorXd values = x.tail(x.size() - n);
  if (values == task.scene_values()) return own;
  return std::make_shared<const TaskSpec>(task.with_scene_values(values));
}

std::shared_ptr<const RunResult> CertificationContext::run_from(models::Plant& plant, const Eigen::VectorXd& x0) const {
  const std::string key(reinterpret_cast<const char*>(x0.data()), sizeof(double) * static_cast<std::size_t>(x0.size()));
  {
    std::lock_guard<std::mutex> lock(runs_mutex_);
    const auto it = runs_.find(key);
    if (it != runs_.end()) return it->second;
  }
  const std::shared_ptr<const TaskSpec> t = task_of(x0);
  const Eigen::VectorXd x = x0.size() > n ? Eigen::VectorXd(x0.head(n)) : x0;  // a wrong size: run_task_from says so
  std::shared_ptr<const RunResult> run;
  if (t.get() == &task) {
    run = std::make_shared<const RunResult>(run_task_from(*design.system, task, plant, x));
  } else {
    models::Plant scene_plant(t->plant_spec());
    run = std::make_shared<const RunResult>(run_task_from(*design.system, *t, scene_plant, x));
  }
  std::lock_guard<std::mutex> lock(runs_mutex_);
  return runs_.emplace(key, std::move(run)).first->second;
}

std::size_t CertificationContext::runs_simulated() const {
  std::lock_guard<std::mutex> lock(runs_mutex_);
  return runs_.size();
}

ControlStep CertificationContext::step_at(const double* x) const {
  std::lock_guard<std::mutex> lock(mutex_);
  return probe_->step_at(x);
}

std::string CertificationContext::trajectory_problem() const {
  if (!discrete) return "no plant closed loop: " + loop_problem;
  return task_loop.problem;
}

// ---- procedures: defaults and the re-deriving recheck -----------------------------------------------------------

ObligationSettings ObligationProcedure::defaults(const TaskSpec& task) const {
  ObligationSettings s;
  s.horizon = task.duration;
  return s;
}

std::vector<std::string> evidence_differences(const Json& a, const Json& b, const std::string& path) {
  std::vector<std::string> out;
  auto add = [&](const std::string& what) { out.push_back(path + ": " + what); };
  if (a.is_number() && b.is_number()) {
    const double x = a.get<double>(), y = b.get<double>();
    if (!(std::abs(x - y) <= kEvidenceRelTol * std::max({1e-3, std::abs(x), std::abs(y)})))
      add("stored " + format_number(x) + ", recomputed " + format_number(y));
  } else if (a.is_object() && b.is_object()) {
    for (const auto& [key, value] : b.items()) {
      if (key == "seconds") continue;
      if (!a.contains(key)) {
        add("missing \"" + key + "\"");
        continue;
      }
      const auto d = evidence_differences(a.at(key), value, path + "." + key);
      out.insert(out.end(), d.begin(), d.end());
    }
    for (const auto& [key, value] : a.items())
      if (!b.contains(key) && key != "seconds") add("\"" + key + "\" is not part of the recomputed evidence");
  } else if (a.is_array() && b.is_array()) {
    if (a.size() != b.size()) {
      add("stored " + std::to_string(a.size()) + " entries, recomputed " + std::to_string(b.size()));
    } else {
      for (std::size_t i = 0; i < a.size(); ++i) {
        const auto d = evidence_differences(a[i], b[i], path + "[" + std::to_string(i) + "]");
        out.insert(out.end(), d.begin(), d.end());
      }
    }
  } else if (a != b) {
    add("stored " + a.dump() + ", recomputed " + b.dump());
  }
  return out;
}

Recheck ObligationProcedure::recheck(CertificationContext& context, const verify::Obligation& stored,
                                     const AuditOptions&) const {
  Recheck r;
  const verify::Obligation again = discharge(context);
  if (again.status != verify::ObligationStatus::kCertified) {
    r.mismatches.push_back(std::string(name()) + ": recomputed from the design, it is " +
                           verify::to_string(again.status) + ": " + again.message);
    return r;
  }
  const std::size_t before = r.mismatches.size();
  for (auto* part : {"settings", "evidence"}) {
    const Json& s = std::string(part) == "settings" ? stored.settings : stored.evidence;
    const Json& c = std::string(part) == "settings" ? again.settings : again.evidence;
    const auto d = evidence_differences(s, c, std::string(name()) + "." + part);
    r.mismatches.insert(r.mismatches.end(), d.begin(), d.end());
  }
  if (r.mismatches.size() == before)
    r.verified.push_back(std::string(name()) + ": re-derived from the design and the task; certified, settings and "
                         "evidence agree");
  return r;
}

// ---- registry loops ---------------------------------------------------------------------------------------------

const ObligationProcedure* find_obligation(const std::string& name) {
  for (const ObligationProcedure* p : obligation_registry())
    if (name == p->name()) return p;
  return nullptr;
}

std::string obligation_names() {
  std::string s;
  for (const ObligationProcedure* p : obligation_registry()) s += (s.empty() ? "" : ", ") + std::string(p->name());
  return s;
}

std::vector<std::string> design_templates(const DesignUnderTest& design) {
  std::vector<std::string> out;
  // The task model's template is the model template producing its kind.
  const std::string kind = controllers::model_kind(design.task_model);
  for (const controllers::TemplateInfo& t : controllers::template_registry())
    if (t.category == controllers::TemplateCategory::kModel && t.model_kind == kind) out.push_back(t.name);
  if (!design.task_controller_template.empty()) out.push_back(design.task_controller_template);
  if (!design.tracking_controller_template.empty()) out.push_back(design.tracking_controller_template);
  return out;
}

namespace {

std::string join_names(const std::vector<std::string>& v) {
  std::string s;
  for (const std::string& x : v) s += (s.empty() ? "" : ", ") + x;
  return s;
}

std::vector<std::string> templates_bringing(const std::string& name) {
  std::vector<std::string> out;
  for (const controllers::TemplateInfo& t : controllers::template_registry())
    if (std::find(t.obligations.begin(), t.obligations.end(), name) != t.obligations.end()) out.push_back(t.name);
  return out;
}

std::vector<std::string> success_kinds_bringing(const std::string& name) {
  std::vector<std::string> out;
  for (const SuccessKind& k : success_kinds())
    if (std::find(k.obligations.begin(), k.obligations.end(), name) != k.obligations.end()) out.push_back(k.name);
  return out;
}

}  // namespace

std::vector<NotRequired> not_required_obligations(const DesignUnderTest& design, const TaskSpec& task) {
  const std::vector<std::string> required = required_obligations(design, task), used = design_templates(design);
  std::vector<NotRequired> out;
  for (const ObligationProcedure* p : obligation_registry()) {
    const std::string name = p->name();
    if (std::find(required.begin(), required.end(), name) != required.end()) continue;
    const std::vector<std::string> bringers = templates_bringing(name), kinds = success_kinds_bringing(name);
    std::string why = bringers.empty() ? "no template brings it"
                                       : "brought only by " + join_names(bringers) + ", which this design does not use";
    if (!kinds.empty())
      why += "; tasks of kind " + join_names(kinds) + " bring it, this task is of kind " + task.success_kind;
    why += " (the design's templates: " + (used.empty() ? std::string("none") : join_names(used)) + ")";
    if (task.obligations.count(name)) why += "; the task file's settings for it were not used";
    out.push_back({name, why});
  }
  return out;
}

std::vector<std::string> required_obligations(const DesignUnderTest& design, const TaskSpec& task) {
  std::vector<std::string> names(kTaskObligations.begin(), kTaskObligations.end());
  if (const SuccessKind* kind = find_success_kind(task.success_kind))
    names.insert(names.end(), kind->obligations.begin(), kind->obligations.end());
  for (const std::string& name : design_templates(design)) {
    const controllers::TemplateInfo& t = controllers::find_template(name);
    names.insert(names.end(), t.obligations.begin(), t.obligations.end());
  }
  std::vector<std::string> out;
  for (const ObligationProcedure* p : obligation_registry())
    if (std::find(names.begin(), names.end(), p->name()) != names.end()) out.push_back(p->name());
  for (const std::string& n : names)
    if (std::find(out.begin(), out.end(), n) == out.end()) out.push_back(n);
  return out;
}

namespace {

verify::Obligation unregistered(const std::string& name) {
  verify::Obligation ob;
  ob.name = name;
  ob.status = verify::ObligationStatus::kInconclusive;
  ob.message = "a template brings this obligation, but no procedure is registered for it (registered: " +
               obligation_names() + ")";
  return ob;
}

}  // namespace

std::vector<verify::Obligation> certify(CertificationContext& context) {
  std::vector<verify::Obligation> out;
  std::string too_slow;  // set once an obligation ran out of its budget: the rest are not attempted
  for (const std::string& name : required_obligations(context.design, context.task)) {
    if (!too_slow.empty()) {
      verify::Obligation ob;
      ob.name = name;
      ob.message = "not attempted: " + too_slow;
      out.push_back(std::move(ob));
      continue;
    }
    if (context.settings.progress) context.settings.progress("obligation " + name);
    check_interrupted("the certification, before obligation " + name);
    const ObligationProcedure* p = find_obligation(name);
    if (!p) {
      out.push_back(unregistered(name));
      continue;
    }
    try {
      const ScopedDeadline budget(context.settings.obligation_budget);
      try {
        out.push_back(p->discharge(context));
      } catch (const BudgetExhausted& e) {
        if (!budget.expired()) throw;  // the enclosing budget: the caller reports it
        verify::Obligation ob;
        ob.name = name;
        ob.message = "its time budget of " + format_number(budget.seconds()) +
                     " s ran out (" + e.what() + "): the design is too slow to check";
        out.push_back(std::move(ob));
        too_slow = "obligation " + name + " ran out of its time budget: the design is too slow to check";
        context.budget_exhausted = true;
      }
    } catch (const Error& e) {
      verify::Obligation ob;
      ob.name = name;
      ob.message = std::string("evaluation failed: ") + e.what();
      out.push_back(std::move(ob));
    }
  }
  return out;
}

Recheck check_obligations(CertificationContext& context, const std::vector<verify::Obligation>& obligations,
                          const AuditOptions& audit) {
  Recheck r;
  const std::vector<std::string> required = required_obligations(context.design, context.task);
  for (const std::string& name : required) {
    if (context.settings.progress) context.settings.progress("checking " + name);
    const auto it = std::find_if(obligations.begin(), obligations.end(),
                                 [&](const verify::Obligation& o) { return o.name == name; });
    const ObligationProcedure* p = find_obligation(name);
    if (it == obligations.end()) {
      r.mismatches.push_back(name + ": required by the design's templates or the task, missing from the certificate");
    } else if (it->status != verify::ObligationStatus::kCertified) {
      r.mismatches.push_back(name + ": " + verify::to_string(it->status) + " in the certificate: " + it->message);
    } else if (!p) {
      r.mismatches.push_back(name + ": no registered procedure can re-derive it");
    } else {
      try {
        Recheck one = p->recheck(context, *it, audit);
        r.mismatches.insert(r.mismatches.end(), one.mismatches.begin(), one.mismatches.end());
        r.verified.insert(r.verified.end(), one.verified.begin(), one.verified.end());
      } catch (const Error& e) {
        r.mismatches.push_back(name + ": the checker could not re-derive it: " + e.what());
      }
    }
  }
  for (const verify::Obligation& o : obligations)
    if (std::find(required.begin(), required.end(), o.name) == required.end())
      r.verified.push_back(o.name + ": not required by this design and task; ignored");
  return r;
}

}  // namespace mcv::exec
