#include "synth/certify.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <mutex>

#include "controllers/linear_controllers.h"
#include "controllers/template.h"
#include "core/error.h"
#include "core/stopwatch.h"
#include "core/format.h"
#include "exec/plant_closed_loop.h"
#include "verify/closed_loop.h"
#include "verify/ensemble.h"
#include "verify/linearize.h"
#include "verify/lqr.h"
#include "verify/lyapunov.h"
#include "verify/sampling.h"
#include "verify/semistability.h"

namespace mcv::synth {
namespace {

using verify::Obligation;
using verify::ObligationStatus;

const std::vector<std::string> kObligationOrder = {"interface",      "riccati",        "model_stability",
                                                   "plant_stability", "model_fidelity", "region_of_attraction"};

std::string fmt(double v) { return format_number(v); }
std::string fmt_vector(const Eigen::VectorXd& x) { return format_vector(x); }

Obligation inconclusive(const std::string& name, const std::string& why) {
  Obligation ob;
  ob.name = name;
  ob.status = ObligationStatus::kInconclusive;
  ob.message = why;
  return ob;
}

// The ControlSystem evaluated at plant states, for the maps of the obligations (task state, torques). One plant
// and one workspace behind a mutex: the maps are called outside the integrations (initial and recorded states),
// where their cost is small against the trajectories'.
class StateProbe {
 public:
  StateProbe(std::shared_ptr<const exec::ControlSystem> system, const models::PlantSpec& spec)
      : system_(std::move(system)), plant_(spec), ws_(system_->make_workspace()), state_(system_->initial_state()) {}

  exec::ControlStep step_at(const double* x) {
    std::lock_guard<std::mutex> lock(mutex_);
    const int nq = plant_.nq();
    plant_.set_state(Eigen::Map<const Eigen::VectorXd>(x, nq), Eigen::Map<const Eigen::VectorXd>(x + nq, nq));
    plant_.measurements(y_);
    return system_->step(y_, state_, ws_);
  }
  int state_dimension() const { return 2 * plant_.nq(); }
  const models::Plant& plant() const { return plant_; }

 private:
  std::shared_ptr<const exec::ControlSystem> system_;
  models::Plant plant_;
  exec::ControlSystem::Workspace ws_;
  exec::ControlSystemState state_;
  models::Measurements y_;
  std::mutex mutex_;
};

// The task's settings of obligation `name`, or the task format's defaults (exec::ObligationSettings) when the task
// does not list it.
const exec::ObligationSettings& settings_of(const exec::TaskSpec& task, const std::string& name) {
  static const exec::ObligationSettings defaults;
  const auto it = task.obligations.find(name);
  return it != task.obligations.end() ? it->second : defaults;
}

verify::SamplingSettings sampling_of(const exec::TaskSpec& task, const std::string& name, const CertifyOptions& o) {
  const exec::ObligationSettings& t = settings_of(task, name);
  verify::SamplingSettings s;
  s.samples = static_cast<std::size_t>(t.samples);
  s.beta = 1.0 - t.confidence;
  s.seed = o.seed;
  s.threads = o.threads;
  return s;
}

// The task's horizon of obligation `name`; `fallback` when the task does not list it (a listed obligation without
// a horizon has the task's duration, exec/task_spec.h).
double horizon_of(const exec::TaskSpec& task, const std::string& name, double fallback) {
  const double h = settings_of(task, name).horizon;
  return h > 0.0 ? h : fallback;
}

// The linear task model closed by the task controller's linearization at z_eq (exact for LQRController).
struct TaskLoop {
  controllers::LinearModel model;
  Eigen::VectorXd z_eq, u_eq;
  Eigen::MatrixXd K;  // du/dz at z_eq (m x p): u = u_eq + K (z - z_eq)
  std::string problem;  // why there is none
};

TaskLoop task_loop(const CompiledDesign& design, const CompileContext& context, const Eigen::VectorXd& z_eq) {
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
    const auto r = c->compute(context.sample, inputs, none, ws.get());
    const Eigen::VectorXd& v = r.outputs.at(out[0].name);
    std::copy(v.data(), v.data() + v.size(), u);
  };
  t.u_eq.resize(lin->n_inputs());
  u_of(z_eq.data(), t.u_eq.data());
  t.K = verify::central_difference_jacobian(u_of, lin->n_inputs(), z_eq);
  return t;
}

std::unique_ptr<verify::ClosedLoop> model_loop(const TaskLoop& t, double period) {
  const controllers::LinearModel m = t.model;
  const Eigen::VectorXd z_eq = t.z_eq, u_eq = t.u_eq;
  const Eigen::MatrixXd K = t.K;
  return verify::make_sampled_data_loop(
      m.n_states(), m.n_inputs(), period,
      [m](double, const double* z, const double* u, double* zdot) {
        Eigen::Map<Eigen::VectorXd>(zdot, m.n_states()) =
            m.A * (Eigen::Map<const Eigen::VectorXd>(z, m.n_states()) - m.x0) +
            m.B * (Eigen::Map<const Eigen::VectorXd>(u, m.n_inputs()) - m.u0);
      },
      [K, z_eq, u_eq, p = m.n_states(), q = m.n_inputs()](double, const double* z, double* u) {
        Eigen::Map<Eigen::VectorXd>(u, q) = u_eq + K * (Eigen::Map<const Eigen::VectorXd>(z, p) - z_eq);
      },
      "task model closed by the task controller (sampled-data)");
}

// The obligations the design's templates bring, plus plant_stability and interface, in kObligationOrder.
std::vector<std::string> required_obligations(const CompiledDesign& d) {
  std::vector<std::string> names = {"interface", "plant_stability"};
  auto add_template = [&](const std::string& template_name) {
    for (const controllers::TemplateInfo& t : controllers::template_registry())
      if (t.name == template_name) names.insert(names.end(), t.obligations.begin(), t.obligations.end());
  };
  if (std::holds_alternative<controllers::LinearModel>(d.task_model)) add_template("setup_linear_model");
  if (!d.task_controller_template.empty()) add_template(d.task_controller_template);
  add_template(d.tracking_controller_template);
  std::vector<std::string> out;
  for (const std::string& n : kObligationOrder)
    if (std::find(names.begin(), names.end(), n) != names.end()) out.push_back(n);
  for (const std::string& n : names)
    if (std::find(out.begin(), out.end(), n) == out.end()) out.push_back(n);
  return out;
}

}  // namespace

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
      s += "  counterexample: initial state " + fmt_vector(c.initial_state) + ", time " + fmt(c.time) +
           " s, value " + fmt(c.value) + (c.what.empty() ? "" : ": " + c.what) + "\n";
    }
  }
  return s.empty() ? "none: every obligation is certified\n" : s;
}

std::vector<std::string> certification_limits() {
  return {
      "region_of_attraction is a sampled claim in task space (trajectories from the sampled initial states "
      "contract to the stated level within the horizon); that the final level set lies inside the basin of the "
      "local plant_stability certificate is not proven.",
      "model_fidelity compares the task model with the plant from the sampled initial set only, over its horizon.",
      "plant_stability is local: the linearization at the equilibrium (one-period ZOH map); semistability is "
      "certified when the redundant arm's self-motion is a manifold of equilibria.",
      "Joint position and velocity limits, self-collision and collisions with the scene are not checked along "
      "trajectories (torque saturation is modelled: the controllers clip at the effort limits).",
      "Sampled claims hold with the stated confidence for the sampling distribution (uniform on the initial "
      "set), not for every state of the set.",
      "Model errors between the Simbody plant and the real robot (friction, actuator dynamics, delays, sensor "
      "noise) are not modelled.",
  };
}

CertificationOutcome certify_design(const CompiledDesign& design, const exec::TaskSpec& task,
                                    const CompileContext& context, const CertifyOptions& options) {
  require(design.system != nullptr, "certify_design: the compiled design has no control system");
  CertificationOutcome out;
  const models::PlantSpec spec = task.plant_spec();
  const double T = task.control_period();
  const std::vector<std::string> required = required_obligations(design);

  // Loops and the probe; a stateful control system cannot become a verify closed loop.
  std::unique_ptr<verify::ClosedLoop> sampled, discrete;
  std::string loop_problem;
  try {
    exec::PlantLoopOptions lo;
    lo.control_period = T;
    sampled = exec::make_plant_closed_loop(design.system, spec, lo);
    lo.time_model = verify::TimeModel::kDiscrete;
    discrete = exec::make_plant_closed_loop(design.system, spec, lo);
  } catch (const Error& e) {
    loop_problem = e.what();
  }
  StateProbe probe(design.system, spec);
  const int nq = probe.plant().nq();
  const int n = 2 * nq;
  const int n_arm = probe.plant().n_arm();

  // Initial state, equilibrium guess and the initial set.
  models::Plant initial(spec);
  task.apply_initial_state(initial);
  const Eigen::VectorXd q_init = initial.q();
  Eigen::VectorXd q_ref = q_init;
  Eigen::VectorXd half = Eigen::VectorXd::Zero(n);
  bool object_deviation = false;
  for (int j = n_arm; j < nq; ++j) {
    q_ref[j] = 0.0;
    half[j] = std::abs(q_init[j]);
    object_deviation = object_deviation || half[j] > 0.0;
  }
  if (!object_deviation) half.head(n_arm).setConstant(0.05);
  Eigen::VectorXd x_eq = exec::plant_loop_state(q_ref);
  std::string equilibrium_problem;
  if (sampled) {
    verify::EquilibriumOptions eo{1e-9, 50, 30};
    const verify::EquilibriumResult r = verify::find_equilibrium(*sampled, x_eq, eo);
    if (r.status == verify::EquilibriumStatus::kConverged) {
      x_eq = r.x;
    } else {
      equilibrium_problem = "no equilibrium of the plant loop near the task's reference state (" + r.message + ")";
    }
  }
  out.x_eq = x_eq;
  const auto initial_set = verify::make_box(x_eq - half, x_eq + half);

  Eigen::VectorXd z_eq;
  std::string task_state_problem;
  try {
    z_eq = probe.step_at(x_eq.data()).task_state;
  } catch (const Error& e) {
    task_state_problem = std::string("the control system fails at the equilibrium: ") + e.what();
  }
  TaskLoop tl;
  if (task_state_problem.empty()) {
    try {
      tl = task_loop(design, context, z_eq);
    } catch (const Error& e) {
      tl.problem = std::string("the task controller cannot be linearized: ") + e.what();
    }
  } else {
    tl.problem = task_state_problem;
  }
  if (tl.problem.empty()) {
    const Eigen::MatrixXd Acl = tl.model.A + tl.model.B * tl.K;
    out.model_eigenvalues = Acl.eigenvalues();
  }
  const auto* lqr = dynamic_cast<const controllers::LqrController*>(design.system->task_controller());

  // Trajectory claims in task space need the executor's map and a linear task loop; otherwise they end
  // inconclusive with the reason.
  auto trajectories_possible = [&](const std::string& name) {
    const std::string why = !discrete ? "no plant closed loop: " + loop_problem : tl.problem;
    if (!why.empty()) out.obligations.push_back(inconclusive(name, why));
    return why.empty();
  };
  for (const std::string& name : required) {
    if (options.progress) options.progress("obligation " + name);
    try {
      if (name == "interface") {
        std::vector<verify::PortWiring> ports;
        auto add_ports = [&](const controllers::Controller* c, const std::vector<std::string>& defs) {
          if (!c) return;
          for (const auto& p : c->input_ports()) {
            const bool wired = std::find(defs.begin(), defs.end(), p.name) != defs.end();
            if (!wired && p.optional) continue;
            ports.push_back({c->info().name + "." + p.name, wired, p.size, 1, wired ? p.size : 0, wired ? 1 : 0});
          }
        };
        add_ports(design.system->task_controller(), design.task_converter_defs);
        add_ports(&design.system->tracking_controller(), design.tracking_converter_defs);
        Eigen::VectorXd box = Eigen::VectorXd::Zero(n);
        box.head(n_arm).setConstant(0.1);
        for (int j = n_arm; j < nq; ++j) box[j] = std::max(0.5, 2.0 * std::abs(q_init[j]));
        box.tail(nq).setConstant(0.5);
        const verify::SamplingSettings s = sampling_of(task, name, options);
        const auto set = verify::make_box(x_eq - box, x_eq + box);
        const Eigen::MatrixXd X = verify::sample_set(*set, s.samples, s.seed);
        verify::ConverterCheck check;
        check.name = "ControlSystem::step (converters and controllers)";
        check.rows = n_arm;
        check.evaluate = [&probe](const Eigen::VectorXd& x) -> Eigen::MatrixXd { return probe.step_at(x.data()).tau; };
        check.inputs.push_back(x_eq);
        check.inputs.push_back(exec::plant_loop_state(q_init));
        for (Eigen::Index i = 0; i < X.cols(); ++i) check.inputs.push_back(X.col(i));
        Obligation ob = verify::check_interface(ports, {check});
        if (ob.status == ObligationStatus::kCertified)
          ob.evidence["statistics"] = verify::make_statistics(s.samples, s.samples, s.seed, s.beta).to_json();
        ob.settings = s.to_json();
        ob.settings["box_half_widths"] = "arm joints 0.1 rad, object joints max(0.5, 2 |initial|), rates 0.5";
        out.obligations.push_back(std::move(ob));
      } else if (name == "riccati" || name == "model_stability") {
        if (!lqr) {
          out.obligations.push_back(inconclusive(name, "the task controller is not an LQRController"));
          continue;
        }
        const controllers::LinearModel& m = lqr->model();
        Eigen::MatrixXd A = m.A, B = m.B;
        verify::RiccatiKind kind = verify::RiccatiKind::kContinuous;
        if (lqr->discrete_period() > 0.0) {
          kind = verify::RiccatiKind::kDiscrete;
          verify::zoh_discretization(m.A, m.B, lqr->discrete_period(), A, B);
        }
        if (name == "riccati") {
          const Eigen::MatrixXd S = Eigen::MatrixXd::Zero(A.rows(), B.cols());
          out.obligations.push_back(verify::check_riccati(kind, A, B, lqr->Q(), lqr->R(), S, lqr->riccati()));
        } else {
          out.obligations.push_back(verify::check_model_stability(kind, A, B, lqr->K()));
        }
      } else if (name == "plant_stability") {
        if (!sampled) {
          out.obligations.push_back(inconclusive(name, "no plant closed loop: " + loop_problem));
          continue;
        }
        if (!equilibrium_problem.empty()) {
          out.obligations.push_back(inconclusive(name, equilibrium_problem));
          continue;
        }
        verify::SemistabilityOptions so;
        out.obligations.push_back(verify::check_plant_semistability(*sampled, x_eq, so));
        try {
          const verify::SampledDataLinearization lin = verify::linearize_sampled_data(*sampled, x_eq);
          out.plant_eigenvalues = lin.Phi.eigenvalues();
        } catch (const Error&) {
          // the obligation above reports the failure
        }
      } else if (name == "model_fidelity") {
        if (!trajectories_possible(name)) continue;
        const auto model = model_loop(tl, T);
        verify::FidelityOptions fo;
        fo.sampling = sampling_of(task, name, options);
        fo.horizon = horizon_of(task, name, 1.0);
        fo.time_points = std::max(10, static_cast<int>(std::lround(fo.horizon * 50.0)));
        fo.tolerance = options.fidelity_tolerance;
        fo.integrator.rtol = 1e-8;
        fo.integrator.atol = 1e-10;
        const int p = tl.model.n_states();
        auto project = [&probe, p](const double* x, double* z) {
          const Eigen::VectorXd v = probe.step_at(x).task_state;
          std::copy(v.data(), v.data() + std::min<Eigen::Index>(p, v.size()), z);
        };
        Obligation ob = verify::check_model_fidelity_from_plant(*model, *discrete, project, *initial_set, fo);
        ob.settings["initial_set"] = "plant states: object joints within their initial deviation, arm at rest";
        out.obligations.push_back(std::move(ob));
      } else if (name == "region_of_attraction") {
        if (!trajectories_possible(name)) continue;
        Stopwatch clock;
        Obligation ob;
        ob.name = name;
        const verify::SamplingSettings s = sampling_of(task, name, options);
        const double horizon = horizon_of(task, name, task.duration);
        ob.settings = s.to_json();
        ob.settings["horizon"] = horizon;
        ob.settings["contraction"] = options.roa_contraction;
        ob.settings["method"] = "sampled task-space contraction of V(z - z_eq) = (z - z_eq)' P (z - z_eq)";
        const Eigen::MatrixXd Acl = tl.model.A + tl.model.B * tl.K;
        const int p = tl.model.n_states();
        if (out.model_eigenvalues.real().maxCoeff() >= 0.0) {
          ob.status = ObligationStatus::kRefuted;
          ob.message = "the task model's closed loop is not stable (spectral abscissa " +
                       fmt(out.model_eigenvalues.real().maxCoeff()) + "): no Lyapunov function";
          ob.seconds = clock.seconds();
          out.obligations.push_back(std::move(ob));
          continue;
        }
        const Eigen::MatrixXd P = verify::solve_continuous_lyapunov(Acl.transpose(), Eigen::MatrixXd::Identity(p, p));
        const Eigen::MatrixXd X0 = verify::sample_set(*initial_set, s.samples, s.seed);
        verify::EnsembleOptions eo;
        eo.horizon = horizon;
        eo.threads = s.threads;
        const int points = 100;
        for (int k = 0; k <= points; ++k) eo.record_times.push_back(horizon * k / points);
        const verify::EnsembleResult r = verify::integrate_ensemble(*discrete, X0, {}, eo);
        auto V = [&](const Eigen::VectorXd& z) { return (z - z_eq).dot(P * (z - z_eq)); };
        std::vector<double> v0(s.samples), v_end(s.samples, NAN);
        double v0_max = 0.0;
        for (std::size_t i = 0; i < s.samples; ++i) {
          v0[i] = V(probe.step_at(X0.col(static_cast<Eigen::Index>(i)).data()).task_state);
          v0_max = std::max(v0_max, v0[i]);
        }
        const double level = options.roa_contraction * v0_max;
        std::size_t passed = 0;
        std::optional<std::size_t> first_bad, first_fail;
        double worst = 0.0;
        out.sampled.times = eo.record_times;
        for (std::size_t i = 0; i < s.samples; ++i) {
          const verify::TrajectoryResult& tr = r.trajectories[i];
          const bool keep = out.sampled.states.size() < 20;
          Eigen::MatrixXd zs;
          if (keep) zs = Eigen::MatrixXd::Constant(p, points + 1, NAN);
          if (tr.status != verify::TrajectoryStatus::kCompleted) {
            if (!first_fail) first_fail = i;
          } else {
            const Eigen::VectorXd z_end = probe.step_at(tr.x_end.data()).task_state;
            v_end[i] = V(z_end);
            worst = std::max(worst, v_end[i] / std::max(v0_max, 1e-300));
            if (v_end[i] <= level) {
              ++passed;
            } else if (!first_bad) {
              first_bad = i;
              verify::Counterexample c;
              c.initial_state = probe.step_at(X0.col(static_cast<Eigen::Index>(i)).data()).task_state;
              c.time = horizon;
              c.value = v_end[i] / std::max(v0_max, 1e-300);
              c.state = z_end;
              c.what = "the task state did not contract: V(z(" + fmt(horizon) + " s)) / max V(z(0)) = " +
                       fmt(c.value) + " > " + fmt(options.roa_contraction) + "; z(end) = " + fmt_vector(z_end);
              ob.counterexample = c;
            }
          }
          if (keep) {
            for (int k = 0; k <= points; ++k)
              if (tr.recorded.col(k).allFinite()) zs.col(k) = probe.step_at(tr.recorded.col(k).data()).task_state;
            out.sampled.states.push_back(zs);
            out.sampled.labels.push_back("sample " + std::to_string(i));
          }
        }
        const verify::SampleStatistics st = verify::make_statistics(s.samples, passed, s.seed, s.beta);
        ob.evidence = Json{{"statistics", st.to_json()},
                           {"P", matrix_to_json(P)},
                           {"z_eq", vector_to_json(z_eq)},
                           {"level", level},
                           {"max_initial_V", v0_max},
                           {"max_final_ratio", worst}};
        if (first_bad) {
          ob.status = ObligationStatus::kRefuted;
          ob.message = "sample " + std::to_string(*first_bad) + ": " + ob.counterexample->what;
        } else if (first_fail) {
          ob.status = ObligationStatus::kInconclusive;
          ob.message = "integration failed for sample " + std::to_string(*first_fail) + ": " +
                       r.trajectories[*first_fail].message;
        } else {
          ob.status = ObligationStatus::kCertified;
          ob.message = "all " + std::to_string(s.samples) + " sampled trajectories contract to V <= " +
                       fmt(options.roa_contraction) + " max V(0) within " + fmt(horizon) + " s (worst ratio " +
                       fmt(worst) + ", epsilon " + fmt(st.epsilon) + " at confidence " + fmt(1.0 - s.beta) + ")";
        }
        ob.seconds = clock.seconds();
        out.obligations.push_back(std::move(ob));
      } else {
        out.obligations.push_back(
            inconclusive(name, "no discharge procedure for this obligation in synthesize yet (template requires it)"));
      }
    } catch (const Error& e) {
      out.obligations.push_back(inconclusive(name, std::string("evaluation failed: ") + e.what()));
    }
  }
  return out;
}

}  // namespace mcv::synth
