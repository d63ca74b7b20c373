#include "verify/obligations.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

#include "core/error.h"
#include "core/stopwatch.h"
#include "core/format.h"
#include "verify/level_set_cover.h"
#include "verify/linear_systems.h"
#include "verify/linearize.h"
#include "verify/lyapunov.h"
#include "verify/safety_index.h"

namespace mcv::verify {

const char* to_string(ObligationStatus s) {
  switch (s) {
    case ObligationStatus::kCertified: return "certified";
    case ObligationStatus::kRefuted: return "refuted";
    case ObligationStatus::kInconclusive: return "inconclusive";
  }
  return "unknown";
}

ObligationStatus obligation_status_from_string(const std::string& s, const std::string& where) {
  if (s == "certified") return ObligationStatus::kCertified;
  if (s == "refuted") return ObligationStatus::kRefuted;
  if (s == "inconclusive") return ObligationStatus::kInconclusive;
  throw InputError(where + ": unknown status \"" + s + "\" (expected certified, refuted or inconclusive)");
}

int exit_code_of(ObligationStatus s) {
  switch (s) {
    case ObligationStatus::kCertified: return static_cast<int>(ExitCode::kSuccess);
    case ObligationStatus::kRefuted: return static_cast<int>(ExitCode::kRefuted);
    case ObligationStatus::kInconclusive: return static_cast<int>(ExitCode::kNumerical);
  }
  return static_cast<int>(ExitCode::kNumerical);
}

ObligationStatus combine(ObligationStatus a, ObligationStatus b) {
  if (a == ObligationStatus::kRefuted || b == ObligationStatus::kRefuted) return ObligationStatus::kRefuted;
  if (a == ObligationStatus::kInconclusive || b == ObligationStatus::kInconclusive)
    return ObligationStatus::kInconclusive;
  return ObligationStatus::kCertified;
}

namespace {

// JSON numbers for doubles that may be non-finite (JSON has no NaN/inf).
Json number(double v) { return std::isfinite(v) ? Json(v) : Json(nullptr); }

Obligation finish(Obligation ob, const Stopwatch& clock) {
  ob.seconds = clock.seconds();
  return ob;
}

std::string fmt(double v) { return format_number(v); }

// A passing sampled claim whose bound says nothing (epsilon >= kMaxCertifiedEpsilon, sampling.h) is inconclusive.
void require_informative_bound(Obligation& ob, const SampleStatistics& st) {
  if (ob.status != ObligationStatus::kCertified || st.bounds_something()) return;
  ob.status = ObligationStatus::kInconclusive;
  ob.message = st.vacuous_reason() + " (" + ob.message + ")";
}
std::string fmt_state(const Eigen::VectorXd& x) { return format_vector(x); }

TimeDomain domain_of(RiccatiKind kind) {
  return kind == RiccatiKind::kContinuous ? TimeDomain::kContinuous : TimeDomain::kDiscrete;
}

// The least stable eigenvalue (largest real part, or modulus) with the real part of its eigenvector.
void least_stable_mode(const Eigen::MatrixXd& M, TimeDomain d, std::complex<double>* lambda, Eigen::VectorXd* dir) {
  Eigen::EigenSolver<Eigen::MatrixXd> es(M, true);
  Eigen::Index best = 0;
  for (Eigen::Index i = 1; i < M.rows(); ++i) {
    const auto a = es.eigenvalues()[i], b = es.eigenvalues()[best];
    if (d == TimeDomain::kContinuous ? a.real() > b.real() : std::abs(a) > std::abs(b)) best = i;
  }
  *lambda = es.eigenvalues()[best];
  Eigen::VectorXcd v = es.eigenvectors().col(best);
  Eigen::VectorXd re = v.real();
  if (re.norm() < 1e-12) re = v.imag();
  *dir = re.normalized();
}

Json eig_evidence(const Eigen::VectorXcd& eigs, TimeDomain d, double margin) {
  const StabilityMargin sm = stability_margin_of(eigs, d, margin);
  Json j{{"eigenvalues", complex_to_json(eigs)}, {"required_margin", margin}, {"margin", number(sm.margin)}};
  j[d == TimeDomain::kContinuous ? "spectral_abscissa" : "spectral_radius"] = number(sm.value);
  return j;
}

Counterexample make_cex(const Eigen::VectorXd& x0, double t, double value, std::string what,
                        const Eigen::VectorXd& state = Eigen::VectorXd()) {
  Counterexample c;
  c.initial_state = x0;
  c.time = t;
  c.value = value;
  c.what = std::move(what);
  c.state = state;
  return c;
}

}  // namespace

Json Counterexample::to_json() const {
  Json j{{"initial_state", vector_to_json(initial_state)}, {"time", number(time)}, {"value", number(value)},
         {"what", what}};
  if (state.size() > 0) j["state"] = vector_to_json(state);
  return j;
}

Json Obligation::to_json() const {
  Json j{{"name", name}, {"status", verify::to_string(status)}, {"message", message}};
  if (counterexample) j["counterexample"] = counterexample->to_json();
  j["evidence"] = evidence;
  j["settings"] = settings;
  j["seconds"] = seconds;
  return j;
}

void SamplingSettings::validate(const std::string& where) const {
  require(samples >= 1, where + ": samples must be >= 1");
  require(beta > 0.0 && beta < 1.0, where + ": beta (1 - confidence) must be in (0, 1)");
  require(threads >= 0, where + ": threads must be >= 0");
}

Json SamplingSettings::to_json() const { return Json{{"samples", samples}, {"seed", seed}, {"beta", beta}}; }

// --- riccati ---------------------------------------------------------------------------------------------------

const char* riccati_kind_name(RiccatiKind kind) {
  return kind == RiccatiKind::kContinuous ? "continuous" : "discrete";
}

Eigen::MatrixXd riccati_gain(RiccatiKind kind, const Eigen::Ref<const Eigen::MatrixXd>& A,
                             const Eigen::Ref<const Eigen::MatrixXd>& B, const Eigen::Ref<const Eigen::MatrixXd>& R,
                             const Eigen::Ref<const Eigen::MatrixXd>& S, const Eigen::Ref<const Eigen::MatrixXd>& X) {
  const Eigen::Index n = A.rows(), m = B.cols();
  require(A.cols() == n && B.rows() == n && R.rows() == m && R.cols() == m && X.rows() == n && X.cols() == n &&
              (S.size() == 0 || (S.rows() == n && S.cols() == m)),
          "riccati_gain: inconsistent sizes of A, B, R, S, X");
  const Eigen::MatrixXd St = S.size() == 0 ? Eigen::MatrixXd::Zero(m, n) : Eigen::MatrixXd(S.transpose());
  const Eigen::MatrixXd H = kind == RiccatiKind::kContinuous ? Eigen::MatrixXd(R) : Eigen::MatrixXd(R + B.transpose() * X * B);
  const Eigen::MatrixXd rhs = kind == RiccatiKind::kContinuous ? Eigen::MatrixXd(B.transpose() * X + St)
                                                                : Eigen::MatrixXd(B.transpose() * X * A + St);
  Eigen::FullPivLU<Eigen::MatrixXd> lu(H);
  if (!lu.isInvertible()) throw NumericalError("riccati_gain: the matrix to invert is singular");
  return lu.solve(rhs);
}

Obligation check_riccati(RiccatiKind kind, const Eigen::Ref<const Eigen::MatrixXd>& A,
                         const Eigen::Ref<const Eigen::MatrixXd>& B, const Eigen::Ref<const Eigen::MatrixXd>& Q,
                         const Eigen::Ref<const Eigen::MatrixXd>& R, const Eigen::Ref<const Eigen::MatrixXd>& S,
                         const RiccatiResult& result, const RiccatiCheckOptions& options) {
  Stopwatch clock;
  const Eigen::Index n = A.rows(), m = B.cols();
  require(A.cols() == n && B.rows() == n && Q.rows() == n && Q.cols() == n && R.rows() == m && R.cols() == m &&
              (S.size() == 0 || (S.rows() == n && S.cols() == m)),
          "check_riccati: inconsistent sizes of A (n x n), B (n x m), Q (n x n), R (m x m), S (n x m)");
  const Eigen::MatrixXd Sf = S.size() == 0 ? Eigen::MatrixXd::Zero(n, m) : Eigen::MatrixXd(S);
  Obligation ob;
  ob.name = "riccati";
  ob.settings = Json{{"kind", riccati_kind_name(kind)},
                     {"residual_tol", options.residual_tol},
                     {"symmetry_tol", options.symmetry_tol},
                     {"psd_tol", options.psd_tol}};
  ob.evidence = Json{{"kind", riccati_kind_name(kind)}, {"A", matrix_to_json(A)}, {"B", matrix_to_json(B)},
                     {"Q", matrix_to_json(Q)},          {"R", matrix_to_json(R)}, {"S", matrix_to_json(Sf)},
                     {"solver_status", to_string(result.status)}, {"solver_message", result.message}};
  if (result.status == RiccatiStatus::kNumericalFailure) {
    ob.status = ObligationStatus::kInconclusive;
    ob.message = "the Riccati solver failed numerically: " + result.message;
    return finish(ob, clock);
  }
  if (result.status == RiccatiStatus::kNoStabilizingSolution) {
    ob.status = ObligationStatus::kRefuted;
    ob.message = "no stabilizing solution: " + result.message;
    return finish(ob, clock);
  }
  const Eigen::MatrixXd& X = result.X;
  const Eigen::MatrixXd& K = result.K;
  require(X.rows() == n && X.cols() == n && K.rows() == m && K.cols() == n, "check_riccati: result has wrong sizes");
  const RiccatiResidual res = riccati_residual(kind, A, B, Q, R, Sf, X);
  const double xnorm = X.norm();
  const double sym_err = (X - X.transpose()).norm();
  const Eigen::MatrixXd Xs = 0.5 * (X + X.transpose());
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(Xs, Eigen::EigenvaluesOnly);
  const double min_eig = es.eigenvalues().size() ? es.eigenvalues().minCoeff() : 0.0;
  const double max_abs_eig = es.eigenvalues().size() ? es.eigenvalues().cwiseAbs().maxCoeff() : 0.0;
  const Eigen::VectorXcd cl = eigenvalues(A - B * K);
  const StabilityMargin sm = stability_margin_of(cl, domain_of(kind));
  ob.evidence["X"] = matrix_to_json(X);
  ob.evidence["K"] = matrix_to_json(K);
  ob.evidence["residual_abs"] = number(res.abs);
  ob.evidence["residual_rel"] = number(res.rel);
  ob.evidence["symmetry_error"] = number(sym_err);
  ob.evidence["min_eigenvalue_X"] = number(min_eig);
  ob.evidence["closed_loop_eigenvalues"] = complex_to_json(cl);
  ob.evidence[kind == RiccatiKind::kContinuous ? "spectral_abscissa" : "spectral_radius"] = number(sm.value);

  std::vector<std::string> failures;
  if (!(res.rel <= options.residual_tol))
    failures.push_back("relative residual " + fmt(res.rel) + " exceeds " + fmt(options.residual_tol));
  if (!(sym_err <= options.symmetry_tol * std::max(1.0, xnorm)))
    failures.push_back("X is not symmetric (||X - X'|| = " + fmt(sym_err) + ")");
  if (!(min_eig >= -options.psd_tol * std::max(1.0, max_abs_eig)))
    failures.push_back("X is not positive semidefinite (smallest eigenvalue " + fmt(min_eig) + ")");
  if (!sm.stable)
    failures.push_back(std::string("A - BK is not ") +
                       (kind == RiccatiKind::kContinuous ? "Hurwitz (spectral abscissa " : "Schur (spectral radius ") +
                       fmt(sm.value) + ")");
  if (failures.empty()) {
    ob.status = ObligationStatus::kCertified;
    ob.message = "stabilizing solution: relative residual " + fmt(res.rel) + ", X symmetric positive semidefinite";
  } else {
    ob.status = ObligationStatus::kRefuted;
    for (std::size_t i = 0; i < failures.size(); ++i) ob.message += (i ? "; " : "") + failures[i];
  }
  return finish(ob, clock);
}

// --- model_stability -------------------------------------------------------------------------------------------

Obligation check_model_stability(RiccatiKind kind, const Eigen::Ref<const Eigen::MatrixXd>& A,
                                 const Eigen::Ref<const Eigen::MatrixXd>& B, const Eigen::Ref<const Eigen::MatrixXd>& K,
                                 double margin) {
  Stopwatch clock;
  const Eigen::Index n = A.rows(), m = B.cols();
  require(n >= 1 && A.cols() == n && B.rows() == n && K.rows() == m && K.cols() == n,
          "check_model_stability: need A (n x n), B (n x m), K (m x n)");
  require(A.allFinite() && B.allFinite() && K.allFinite(), "check_model_stability: entries must be finite");
  require(std::isfinite(margin) && margin >= 0.0, "check_model_stability: margin must be finite and >= 0");
  const TimeDomain d = domain_of(kind);
  const Eigen::MatrixXd Acl = A - B * K;
  const Eigen::VectorXcd eigs = eigenvalues(Acl);
  const StabilityMargin sm = stability_margin_of(eigs, d, margin);
  Obligation ob;
  ob.name = "model_stability";
  ob.settings = Json{{"kind", riccati_kind_name(kind)}, {"margin", margin}};
  ob.evidence = eig_evidence(eigs, d, margin);
  ob.evidence["kind"] = riccati_kind_name(kind);
  ob.evidence["A"] = matrix_to_json(A);
  ob.evidence["B"] = matrix_to_json(B);
  ob.evidence["K"] = matrix_to_json(K);
  const char* region = d == TimeDomain::kContinuous ? "Re(lambda) < -margin" : "|lambda| < 1 - margin";
  if (sm.stable) {
    ob.status = ObligationStatus::kCertified;
    ob.message = std::string("eig(A - BK) in ") + region + " (stability margin " + fmt(sm.margin) + ")";
  } else {
    std::complex<double> lambda;
    Eigen::VectorXd dir;
    least_stable_mode(Acl, d, &lambda, &dir);
    ob.status = ObligationStatus::kRefuted;
    ob.message = "eigenvalue " + format_complex(lambda) + " of A - BK violates " + region + " (margin " +
                 fmt(sm.margin) + ", required " + fmt(margin) + ")";
    ob.counterexample = make_cex(dir, 0.0, d == TimeDomain::kContinuous ? lambda.real() : std::abs(lambda),
                                 "initial state along the least stable mode " + format_complex(lambda));
  }
  return finish(ob, clock);
}

// --- plant_stability -------------------------------------------------------------------------------------------

Obligation check_plant_stability(const ClosedLoop& loop_in, const Eigen::Ref<const Eigen::VectorXd>& x_eq,
                                 const PlantStabilityOptions& options) {
  Stopwatch clock;
  const int n = loop_in.state_dimension();
  require(x_eq.size() == n, "check_plant_stability: x_eq has size " + std::to_string(x_eq.size()) + ", expected " +
                                std::to_string(n));
  require(std::isfinite(options.margin) && options.margin >= 0.0, "check_plant_stability: margin must be >= 0");
  auto loop = loop_in.clone();
  const double t = options.t;
  Obligation ob;
  ob.name = "plant_stability";
  ob.settings = Json{{"margin", options.margin}, {"equilibrium_tol", options.equilibrium_tol},
                     {"time_model", to_string(loop->time_model())}};
  ob.evidence = Json{{"x_eq", vector_to_json(x_eq)}, {"time_model", to_string(loop->time_model())}};
  try {
    Eigen::VectorXd r(n);
    std::vector<std::string> failures;
    Eigen::MatrixXd critical;  // the matrix whose mode gives the counterexample
    TimeDomain critical_domain = TimeDomain::kContinuous;
    std::complex<double> lambda;
    Eigen::VectorXd dir;
    switch (loop->time_model()) {
      case TimeModel::kContinuous: {
        const ContinuousLinearization lin = linearize_continuous(*loop, x_eq, t);
        r = lin.F0;
        const Eigen::VectorXcd e = eigenvalues(lin.A);
        const StabilityMargin sm = stability_margin_of(e, TimeDomain::kContinuous, options.margin);
        ob.evidence["A"] = matrix_to_json(lin.A);
        ob.evidence["continuous"] = eig_evidence(e, TimeDomain::kContinuous, options.margin);
        if (!sm.stable) {
          failures.push_back("the linearization dF/dx has spectral abscissa " + fmt(sm.value));
          critical = lin.A;
        }
        break;
      }
      case TimeModel::kSampledData: {
        const SampledDataLinearization lin = linearize_sampled_data(*loop, x_eq, t);
        r = lin.f0;
        const Eigen::VectorXcd ec = eigenvalues(lin.A_cl), ed = eigenvalues(lin.Phi);
        const StabilityMargin smc = stability_margin_of(ec, TimeDomain::kContinuous, options.margin);
        const StabilityMargin smd = stability_margin_of(ed, TimeDomain::kDiscrete, options.margin);
        ob.evidence["period"] = lin.T;
        ob.evidence["u_eq"] = vector_to_json(lin.u0);
        ob.evidence["A_c"] = matrix_to_json(lin.A_c);
        ob.evidence["B_c"] = matrix_to_json(lin.B_c);
        ob.evidence["K_x"] = matrix_to_json(lin.K_x);
        ob.evidence["Phi"] = matrix_to_json(lin.Phi);
        ob.evidence["continuous"] = eig_evidence(ec, TimeDomain::kContinuous, options.margin);
        ob.evidence["sampled_data"] = eig_evidence(ed, TimeDomain::kDiscrete, options.margin);
        if (!smc.stable) {
          failures.push_back("the continuous closed loop A_c + B_c K_x has spectral abscissa " + fmt(smc.value));
          critical = lin.A_cl;
        }
        if (!smd.stable) {
          failures.push_back("the one-period sampled-data map (T = " + fmt(lin.T) + ") has spectral radius " +
                             fmt(smd.value));
          critical = lin.Phi;
          critical_domain = TimeDomain::kDiscrete;
        }
        break;
      }
      case TimeModel::kDiscrete: {
        const Eigen::MatrixXd J = local_stability_matrix(*loop, x_eq, t);
        loop->step(t, x_eq.data(), r.data());
        r -= x_eq;
        const Eigen::VectorXcd e = eigenvalues(J);
        const StabilityMargin sm = stability_margin_of(e, TimeDomain::kDiscrete, options.margin);
        ob.evidence["Phi"] = matrix_to_json(J);
        ob.evidence["sampled_data"] = eig_evidence(e, TimeDomain::kDiscrete, options.margin);
        if (!sm.stable) {
          failures.push_back("the step map Jacobian has spectral radius " + fmt(sm.value));
          critical = J;
          critical_domain = TimeDomain::kDiscrete;
        }
        break;
      }
    }
    const double res = r.lpNorm<Eigen::Infinity>();
    ob.evidence["equilibrium_residual"] = number(res);
    if (!(res <= options.equilibrium_tol)) {
      ob.status = ObligationStatus::kInconclusive;
      ob.message = "x_eq is not an equilibrium (residual " + fmt(res) + " > " + fmt(options.equilibrium_tol) + ")";
      return finish(ob, clock);
    }
    if (failures.empty()) {
      ob.status = ObligationStatus::kCertified;
      ob.message = loop->time_model() == TimeModel::kSampledData
                       ? "continuous spectrum in the open left half plane and sampled-data spectral radius below 1"
                       : "linearization stable";
      return finish(ob, clock);
    }
    ob.status = ObligationStatus::kRefuted;
    for (std::size_t i = 0; i < failures.size(); ++i) ob.message += (i ? "; " : "") + failures[i];
    least_stable_mode(critical, critical_domain, &lambda, &dir);
    ob.counterexample = make_cex(x_eq + 1e-3 * dir, 0.0,
                                 critical_domain == TimeDomain::kContinuous ? lambda.real() : std::abs(lambda),
                                 "perturbation of the equilibrium along the unstable mode " + format_complex(lambda));
  } catch (const NumericalError& e) {
    ob.status = ObligationStatus::kInconclusive;
    ob.message = std::string("linearization failed: ") + e.what();
  }
  return finish(ob, clock);
}

// --- model_fidelity --------------------------------------------------------------------------------------------

namespace {

// The fidelity comparison from matched initial states: Z0 (task model) and X0 (plant), column i of each.
Obligation fidelity_from(const ClosedLoop& model, const ClosedLoop& plant,
                         const std::function<void(const double* x, double* z)>& project, const Eigen::MatrixXd& Z0,
                         const Eigen::MatrixXd& X0, const FidelityOptions& options, Stopwatch& clock) {
  const int p = model.state_dimension();
  const std::size_t N = options.sampling.samples;
  Obligation ob;
  ob.name = "model_fidelity";
  ob.settings = options.sampling.to_json();
  ob.settings["horizon"] = options.horizon;
  ob.settings["time_points"] = options.time_points;
  ob.settings["tolerance"] = options.tolerance;
  ob.settings["rtol"] = options.integrator.rtol;

  EnsembleOptions eo;
  eo.integrator = options.integrator;
  eo.horizon = options.horizon;
  eo.threads = options.sampling.threads;
  for (int k = 1; k <= options.time_points; ++k) eo.record_times.push_back(options.horizon * k / options.time_points);
  const EnsembleResult rm = integrate_ensemble(model, Z0, {}, eo);
  const EnsembleResult rp = integrate_ensemble(plant, X0, {}, eo);

  std::size_t passed = 0;
  double worst = 0.0, sum = 0.0;
  std::optional<std::size_t> first_bad, first_fail;
  Eigen::VectorXd z(p);
  for (std::size_t i = 0; i < N; ++i) {
    const TrajectoryResult& a = rm.trajectories[i];
    const TrajectoryResult& b = rp.trajectories[i];
    if (a.status != TrajectoryStatus::kCompleted || b.status != TrajectoryStatus::kCompleted) {
      if (!first_fail) first_fail = i;
      continue;
    }
    double err = 0.0, scale = std::max(options.scale_floor, Z0.col(static_cast<Eigen::Index>(i)).norm());
    int k_err = 0;
    for (int k = 0; k < options.time_points; ++k) {
      project(b.recorded.col(k).data(), z.data());
      scale = std::max(scale, z.norm());
      const double e = (a.recorded.col(k) - z).norm();
      if (e > err) {
        err = e;
        k_err = k;
      }
    }
    const double rel = err / scale;
    sum += rel;
    if (rel > worst) worst = rel;
    if (rel <= options.tolerance) {
      ++passed;
    } else if (!first_bad) {
      first_bad = i;
      project(b.recorded.col(k_err).data(), z.data());
      const Eigen::VectorXd zm = a.recorded.col(k_err);
      ob.counterexample = make_cex(Z0.col(static_cast<Eigen::Index>(i)), eo.record_times[static_cast<std::size_t>(k_err)],
                                   rel,
                                   "normalized error between the task model's and the plant's task-state response " +
                                       fmt(rel) + " exceeds " + fmt(options.tolerance) + ": at t = " +
                                       fmt(eo.record_times[static_cast<std::size_t>(k_err)]) +
                                       " s the task model predicts z = " + fmt_state(zm) +
                                       ", the plant has z = " + fmt_state(z));
      ob.counterexample->state = z;
    }
  }
  const SampleStatistics st = make_statistics(N, passed, options.sampling.seed, options.sampling.beta);
  ob.evidence = Json{{"statistics", st.to_json()}, {"max_normalized_error", worst},
                     {"mean_normalized_error", N ? sum / static_cast<double>(N) : 0.0}};
  if (first_bad) {
    ob.status = ObligationStatus::kRefuted;
    ob.message = "sample " + std::to_string(*first_bad) + ": " + ob.counterexample->what;
  } else if (first_fail) {
    const TrajectoryResult& a = rm.trajectories[*first_fail];
    ob.status = ObligationStatus::kInconclusive;
    ob.message = "integration failed for sample " + std::to_string(*first_fail) + ": " +
                 (a.status == TrajectoryStatus::kFailed ? a.message : rp.trajectories[*first_fail].message);
  } else {
    ob.status = ObligationStatus::kCertified;
    ob.message = "task model predicts the plant within normalized error " + fmt(worst) + " on " + std::to_string(N) +
                 " samples (epsilon " + fmt(st.epsilon) + ")";
  }
  require_informative_bound(ob, st);
  return finish(ob, clock);
}

void check_fidelity_options(const FidelityOptions& options) {
  options.sampling.validate("check_model_fidelity");
  require(options.time_points >= 1 && options.horizon > 0.0, "check_model_fidelity: need horizon > 0, time_points >= 1");
}

}  // namespace

Obligation check_model_fidelity(const ClosedLoop& model, const ClosedLoop& plant, const FidelityMaps& maps,
                                const Set& initial_task_states, const FidelityOptions& options) {
  Stopwatch clock;
  check_fidelity_options(options);
  require(static_cast<bool>(maps.lift) && static_cast<bool>(maps.project), "check_model_fidelity: maps are empty");
  require(initial_task_states.dimension() == model.state_dimension(),
          "check_model_fidelity: the initial set must live in the task model's state space");
  const std::size_t N = options.sampling.samples;
  const Eigen::MatrixXd Z0 = sample_set(initial_task_states, N, options.sampling.seed);
  Eigen::MatrixXd X0(plant.state_dimension(), static_cast<Eigen::Index>(N));
  for (std::size_t i = 0; i < N; ++i)
    maps.lift(Z0.col(static_cast<Eigen::Index>(i)).data(), X0.col(static_cast<Eigen::Index>(i)).data());
  return fidelity_from(model, plant, maps.project, Z0, X0, options, clock);
}

Obligation check_model_fidelity_from_plant(const ClosedLoop& model, const ClosedLoop& plant,
                                           const std::function<void(const double* x, double* z)>& project,
                                           const Set& initial_plant_states, const FidelityOptions& options) {
  Stopwatch clock;
  check_fidelity_options(options);
  require(static_cast<bool>(project), "check_model_fidelity: the projection is empty");
  require(initial_plant_states.dimension() == plant.state_dimension(),
          "check_model_fidelity: the initial set must live in the plant's state space");
  const std::size_t N = options.sampling.samples;
  const Eigen::MatrixXd X0 = sample_set(initial_plant_states, N, options.sampling.seed);
  Eigen::MatrixXd Z0(model.state_dimension(), static_cast<Eigen::Index>(N));
  for (std::size_t i = 0; i < N; ++i)
    project(X0.col(static_cast<Eigen::Index>(i)).data(), Z0.col(static_cast<Eigen::Index>(i)).data());
  return fidelity_from(model, plant, project, Z0, X0, options, clock);
}

// --- region_of_attraction --------------------------------------------------------------------------------------

Obligation check_region_of_attraction(const ClosedLoop& loop_in, const Eigen::Ref<const Eigen::VectorXd>& x_eq_in,
                                      const Set& initial_set, const RoaOptions& options) {
  Stopwatch clock;
  options.sampling.validate("check_region_of_attraction");
  const int n = loop_in.state_dimension();
  require(x_eq_in.size() == n && initial_set.dimension() == n,
          "check_region_of_attraction: x_eq and the initial set must have the loop's state dimension");
  require(options.directions >= 1 && options.radial_points >= 2 && options.level_samples >= 1 &&
              options.level_scale > 0.0 && options.horizon > 0.0,
          "check_region_of_attraction: invalid options");
  const Eigen::VectorXd x_eq = x_eq_in;
  const TimeModel model = loop_in.time_model();
  const bool discrete = model != TimeModel::kContinuous;
  const TimeDomain dom = discrete ? TimeDomain::kDiscrete : TimeDomain::kContinuous;
  const int threads = options.sampling.threads;
  const std::uint64_t seed = options.sampling.seed;
  Obligation ob;
  ob.name = "region_of_attraction";
  ob.settings = options.sampling.to_json();
  ob.settings["level_samples"] = options.level_samples;
  ob.settings["directions"] = options.directions;
  ob.settings["radial_points"] = options.radial_points;
  ob.settings["level_scale"] = options.level_scale;
  ob.settings["horizon"] = options.horizon;
  ob.settings["rtol"] = options.integrator.rtol;
  ob.settings["method"] = to_string(options.integrator.method);
  ob.evidence = Json{{"x_eq", vector_to_json(x_eq)}, {"time_model", to_string(model)}};
  try {
    auto lp = loop_in.clone();
    const Eigen::MatrixXd M = local_stability_matrix(*lp, x_eq, options.t0);
    const Eigen::VectorXcd eigs = eigenvalues(M);
    const StabilityMargin sm = stability_margin_of(eigs, dom);
    ob.evidence["stability_matrix"] = matrix_to_json(M);
    ob.evidence["linearization"] = eig_evidence(eigs, dom, 0.0);
    if (!sm.stable) {
      std::complex<double> lambda;
      Eigen::VectorXd dir;
      least_stable_mode(M, dom, &lambda, &dir);
      ob.status = ObligationStatus::kRefuted;
      ob.message = "the linearization at x_eq is unstable (eigenvalue " + format_complex(lambda) + ")";
      ob.counterexample = make_cex(x_eq + 1e-3 * dir, 0.0, discrete ? std::abs(lambda) : lambda.real(),
                                   "perturbation along the unstable mode " + format_complex(lambda));
      return finish(ob, clock);
    }
    const Eigen::MatrixXd I = Eigen::MatrixXd::Identity(n, n);
    Eigen::MatrixXd P = discrete ? solve_discrete_lyapunov(M.transpose(), I) : solve_continuous_lyapunov(M.transpose(), I);
    P = 0.5 * (P + P.transpose());
    Eigen::LLT<Eigen::MatrixXd> llt(P);
    if (llt.info() != Eigen::Success) throw NumericalError("the Lyapunov matrix P is not positive definite");
    // x = x_eq + r L^{-T} s with |s| = 1 gives V(x) = r^2.
    const Eigen::MatrixXd LinvT = llt.matrixU().solve(I);
    auto V = [&](const double* x) {
      const Eigen::VectorXd dx = Eigen::Map<const Eigen::VectorXd>(x, n) - x_eq;
      return dx.dot(P * dx);
    };
    ob.evidence["P"] = matrix_to_json(P);

    // Per-worker decrease test: V_dot < 0 (continuous) or V(Phi(x)) < V(x) (maps).
    const int workers = resolve_threads(threads, static_cast<std::size_t>(std::max<std::size_t>(options.level_samples, options.directions)));
    std::vector<std::unique_ptr<ClosedLoop>> loops(static_cast<std::size_t>(workers));
    std::vector<std::unique_ptr<TrajectoryIntegrator>> maps(static_cast<std::size_t>(workers));
    static const std::vector<Event> kNoEvents;
    for (int k = 0; k < workers; ++k) {
      loops[static_cast<std::size_t>(k)] = loop_in.clone();
      if (model == TimeModel::kSampledData)
        maps[static_cast<std::size_t>(k)] =
            std::make_unique<TrajectoryIntegrator>(*loops[static_cast<std::size_t>(k)], kNoEvents, options.map_integrator);
    }
    auto decreases = [&](int k, const Eigen::VectorXd& x) -> bool {
      ClosedLoop& l = *loops[static_cast<std::size_t>(k)];
      const double v = V(x.data());
      if (model == TimeModel::kContinuous) {
        Eigen::VectorXd f(n);
        l.rhs(options.t0, x.data(), nullptr, f.data());
        const double vdot = 2.0 * (x - x_eq).dot(P * f);
        return std::isfinite(vdot) && vdot < 0.0;
      }
      Eigen::VectorXd y(n);
      if (model == TimeModel::kDiscrete) {
        l.step(options.t0, x.data(), y.data());
      } else {
        const TrajectoryResult r = maps[static_cast<std::size_t>(k)]->run(x, options.t0, options.t0 + l.period());
        if (r.status != TrajectoryStatus::kCompleted) return false;
        y = r.x_end;
      }
      const double vn = V(y.data());
      return std::isfinite(vn) && vn < v;
    };
    auto no_init = [](int) {};

    const Eigen::MatrixXd X0 = sample_set(initial_set, options.sampling.samples, seed);
    double v0max = 0.0;
    for (Eigen::Index i = 0; i < X0.cols(); ++i) v0max = std::max(v0max, V(X0.col(i).data()));
    const double r_max = std::sqrt(options.level_scale * (v0max > 0.0 ? v0max : 1.0));

    // Radial scan: the largest verified radius along each direction (geometric grid).
    const int K = options.radial_points;
    std::vector<double> radii(static_cast<std::size_t>(K));
    for (int k = 0; k < K; ++k) radii[static_cast<std::size_t>(k)] = r_max * std::pow(1e-4, 1.0 - double(k) / (K - 1));
    std::vector<double> dir_level(static_cast<std::size_t>(options.directions));
    const std::uint64_t dir_seed = mix_seed(seed, 0xD1EC7104ull);
    parallel_for(static_cast<std::size_t>(options.directions), workers, no_init, [&](int k, std::size_t d) {
      Rng rng = sample_stream(dir_seed, d);
      Eigen::VectorXd s(n);
      sample_unit_ball(rng, n, s.data());
      s.normalize();
      const Eigen::VectorXd e = LinvT * s;
      double level = r_max * r_max;
      for (int j = 0; j < K; ++j) {
        if (!decreases(k, x_eq + radii[static_cast<std::size_t>(j)] * e)) {
          level = j == 0 ? 0.0 : radii[static_cast<std::size_t>(j) - 1] * radii[static_cast<std::size_t>(j) - 1];
          break;
        }
      }
      dir_level[d] = level;
    });
    double c = *std::min_element(dir_level.begin(), dir_level.end());
    ob.evidence["radial_scan_level"] = c;
    ob.evidence["r_max_squared"] = r_max * r_max;
    if (!(c > 0.0)) {
      ob.status = ObligationStatus::kInconclusive;
      ob.message = "no Lyapunov sublevel set verified: V does not decrease even at the smallest scanned radius";
      return finish(ob, clock);
    }
    // Uniform check of {V <= c}; shrink c below failing points.
    const std::size_t L = options.level_samples;
    std::vector<char> ok(L);
    Eigen::MatrixXd pts(n, static_cast<Eigen::Index>(L));
    bool level_ok = false;
    int rounds = 0;
    for (; rounds < 10 && !level_ok; ++rounds) {
      const std::uint64_t level_seed = mix_seed(seed, 0x1E7E1000ull + static_cast<std::uint64_t>(rounds));
      parallel_for(L, workers, no_init, [&](int k, std::size_t i) {
        Rng rng = sample_stream(level_seed, i);
        Eigen::VectorXd u(n);
        sample_unit_ball(rng, n, u.data());
        const Eigen::VectorXd x = x_eq + std::sqrt(c) * (LinvT * u);
        pts.col(static_cast<Eigen::Index>(i)) = x;
        ok[i] = decreases(k, x) ? 1 : 0;
      });
      double vmin_fail = std::numeric_limits<double>::infinity();
      for (std::size_t i = 0; i < L; ++i)
        if (!ok[i]) vmin_fail = std::min(vmin_fail, V(pts.col(static_cast<Eigen::Index>(i)).data()));
      if (std::isinf(vmin_fail)) level_ok = true;
      else c = 0.99 * vmin_fail;
    }
    const SampleStatistics level_stats =
        make_statistics(L, level_ok ? L : 0, mix_seed(seed, 0x1E7E1000ull + static_cast<std::uint64_t>(rounds - 1)),
                        options.sampling.beta);
    ob.evidence["level"] = c;
    ob.evidence["level_rounds"] = rounds;
    ob.evidence["level_statistics"] = level_stats.to_json();
    if (!level_ok) {
      ob.status = ObligationStatus::kInconclusive;
      ob.message = "no Lyapunov sublevel set passed the sampled decrease check after 10 shrinking rounds";
      return finish(ob, clock);
    }

    // Trajectories from the initial set must enter {V <= c}.
    const double v_div = options.divergence_factor * r_max * r_max;
    std::vector<Event> events{
        {"entered the certified sublevel set", [&](double, const double* x) { return V(x) - c; },
         EventDirection::kFalling},
        {"diverged", [&](double, const double* x) { return V(x) - v_div; }, EventDirection::kRising}};
    EnsembleOptions eo;
    eo.integrator = options.integrator;
    eo.t0 = options.t0;
    eo.horizon = options.horizon;
    eo.threads = threads;
    const EnsembleResult ens = integrate_ensemble(loop_in, X0, events, eo);
    std::size_t converged = 0;
    std::optional<std::size_t> first_bad, first_fail;
    double worst_time = 0.0;
    for (std::size_t i = 0; i < ens.trajectories.size(); ++i) {
      const TrajectoryResult& r = ens.trajectories[i];
      if (r.status == TrajectoryStatus::kEvent && r.event == 0) {
        ++converged;
        worst_time = std::max(worst_time, r.t_end - options.t0);
      } else if (r.status == TrajectoryStatus::kFailed) {
        if (!first_fail) first_fail = i;
      } else if (!first_bad) {
        first_bad = i;
        const bool diverged = r.status == TrajectoryStatus::kEvent;
        ob.counterexample = make_cex(
            X0.col(static_cast<Eigen::Index>(i)), r.t_end, V(r.x_end.data()),
            diverged ? "trajectory diverged (V = " + fmt(V(r.x_end.data())) + ")"
                     : "trajectory did not enter the certified sublevel set {V <= " + fmt(c) + "} within the horizon " +
                           fmt(options.horizon) + " (V = " + fmt(V(r.x_end.data())) + " at the end)",
            r.x_end);
      }
    }
    const SampleStatistics st = make_statistics(X0.cols(), converged, seed, options.sampling.beta);
    ob.evidence["trajectory_statistics"] = st.to_json();
    ob.evidence["converged"] = converged;
    ob.evidence["max_entry_time"] = worst_time;
    if (first_bad) {
      ob.status = ObligationStatus::kRefuted;
      ob.message = "sample " + std::to_string(*first_bad) + " from " + fmt_state(X0.col(static_cast<Eigen::Index>(*first_bad))) +
                   ": " + ob.counterexample->what;
    } else if (first_fail) {
      ob.status = ObligationStatus::kInconclusive;
      ob.message = "integration failed for sample " + std::to_string(*first_fail) + ": " +
                   ens.trajectories[*first_fail].message;
    } else {
      ob.status = ObligationStatus::kCertified;
      ob.message = "all " + std::to_string(converged) + " sampled trajectories entered the certified sublevel set {V <= " +
                   fmt(c) + "} (epsilon " + fmt(st.epsilon) + " at confidence 1 - " + fmt(options.sampling.beta) + ")";
    }
    require_informative_bound(ob, level_stats);
    require_informative_bound(ob, st);
  } catch (const NumericalError& e) {
    ob.status = ObligationStatus::kInconclusive;
    ob.message = e.what();
  }
  return finish(ob, clock);
}

// --- sampled set conditions ------------------------------------------------------------------------------------

Obligation check_sign_on_set(const std::string& name, const Set& set, const ScalarFunction& phi,
                             SignCondition condition, const SamplingSettings& sampling) {
  Stopwatch clock;
  sampling.validate("check_sign_on_set");
  require(phi.dimension == set.dimension() && static_cast<bool>(phi.value), "check_sign_on_set: phi and set mismatch");
  Obligation ob;
  ob.name = name;
  ob.settings = sampling.to_json();
  ob.settings["condition"] = condition == SignCondition::kNonPositive ? "phi <= 0" : "phi > 0";
  try {
    const Eigen::MatrixXd X = sample_set(set, sampling.samples, sampling.seed);
    std::vector<double> values(sampling.samples);
    parallel_for(sampling.samples, sampling.threads, {}, [&](int, std::size_t i) {
      values[i] = phi.value(X.col(static_cast<Eigen::Index>(i)).data());
    });
    std::size_t passed = 0;
    std::optional<std::size_t> first_bad;
    for (std::size_t i = 0; i < values.size(); ++i) {
      const bool good = condition == SignCondition::kNonPositive ? values[i] <= 0.0 : values[i] > 0.0;
      if (good) ++passed;
      else if (!first_bad) first_bad = i;
    }
    const SampleStatistics st = make_statistics(sampling.samples, passed, sampling.seed, sampling.beta);
    ob.evidence = Json{{"statistics", st.to_json()}, {"set", set.to_json()}};
    if (first_bad) {
      const Eigen::VectorXd x = X.col(static_cast<Eigen::Index>(*first_bad));
      ob.status = ObligationStatus::kRefuted;
      ob.counterexample = make_cex(x, 0.0, values[*first_bad],
                                   std::string("phi = ") + fmt(values[*first_bad]) +
                                       (condition == SignCondition::kNonPositive ? " > 0" : " <= 0") +
                                       " at a sampled state of the set");
      ob.message = "sample " + std::to_string(*first_bad) + " at " + fmt_state(x) + ": " + ob.counterexample->what;
    } else {
      ob.status = ObligationStatus::kCertified;
      ob.message = std::to_string(passed) + " samples pass (epsilon " + fmt(st.epsilon) + ")";
    }
    require_informative_bound(ob, st);
  } catch (const NumericalError& e) {
    ob.status = ObligationStatus::kInconclusive;
    ob.message = e.what();
  }
  return finish(ob, clock);
}

// --- trajectory claims -----------------------------------------------------------------------------------------

namespace {

Json integration_settings(const InvarianceOptions& o) {
  Json j = o.sampling.to_json();
  j["horizon"] = o.horizon;
  j["threshold"] = o.threshold;
  j["method"] = to_string(o.integrator.method);
  j["rtol"] = o.integrator.rtol;
  j["atol"] = o.integrator.atol;
  j["stop_at_first_violation"] = o.stop_at_first_violation;
  return j;
}

// Integrates from X0 with one violation event and turns the outcome into an obligation.
void trajectory_claim(Obligation& ob, const ClosedLoop& loop, const Eigen::MatrixXd& X0, const Event& event,
                      const InvarianceOptions& o, const std::function<std::string(const TrajectoryResult&)>& describe,
                      const std::function<double(const TrajectoryResult&)>& value) {
  EnsembleOptions eo;
  eo.integrator = o.integrator;
  eo.t0 = o.t0;
  eo.horizon = o.horizon;
  eo.threads = o.sampling.threads;
  eo.stop_at_first_event = o.stop_at_first_violation;
  const std::vector<Event> events{event};
  const EnsembleResult ens = integrate_ensemble(loop, X0, events, eo);
  const std::size_t N = static_cast<std::size_t>(X0.cols());
  const SampleStatistics st = make_statistics(N, ens.completed, o.sampling.seed, o.sampling.beta);
  ob.evidence["statistics"] = st.to_json();
  ob.evidence["trajectories"] = Json{{"completed", ens.completed}, {"violations", ens.events},
                                     {"failed", ens.failed}, {"skipped", ens.skipped}};
  if (ens.first_event) {
    const std::size_t i = *ens.first_event;
    const TrajectoryResult& r = ens.trajectories[i];
    ob.status = ObligationStatus::kRefuted;
    ob.counterexample = make_cex(X0.col(static_cast<Eigen::Index>(i)), r.t_end, value(r), describe(r), r.x_end);
    ob.message = "sample " + std::to_string(i) + " from " + fmt_state(X0.col(static_cast<Eigen::Index>(i))) + ": " +
                 ob.counterexample->what;
  } else if (ens.first_failure) {
    const std::size_t i = *ens.first_failure;
    ob.status = ObligationStatus::kInconclusive;
    ob.message = "integration failed for sample " + std::to_string(i) + " at t = " +
                 fmt(ens.trajectories[i].t_end) + ": " + ens.trajectories[i].message;
  } else {
    ob.status = ObligationStatus::kCertified;
    ob.message = "no violation in " + std::to_string(N) + " sampled trajectories over the horizon " + fmt(o.horizon) +
                 " (epsilon " + fmt(st.epsilon) + " at confidence 1 - " + fmt(o.sampling.beta) + ")";
  }
  require_informative_bound(ob, st);
}

}  // namespace

Obligation check_safety_invariance(const ClosedLoop& loop, const ScalarFunction& phi, const Set& region,
                                   const InvarianceOptions& options) {
  Stopwatch clock;
  options.sampling.validate("check_safety_invariance");
  const int n = loop.state_dimension();
  require(phi.dimension == n && region.dimension() == n && static_cast<bool>(phi.value),
          "check_safety_invariance: phi, region and loop must have the same dimension");
  require(options.horizon > 0.0, "check_safety_invariance: horizon must be > 0");
  Obligation ob;
  ob.name = "safety_invariance";
  ob.settings = integration_settings(options);
  ob.settings["delta"] = options.sampler.delta;
  ob.settings["boundary_fraction"] = options.sampler.boundary_fraction;
  ob.evidence["region"] = region.to_json();
  try {
    const std::size_t N = options.sampling.samples;
    Eigen::MatrixXd X0(n, static_cast<Eigen::Index>(N));
    parallel_for(N, options.sampling.threads, {}, [&](int, std::size_t i) {
      Rng rng = sample_stream(options.sampling.seed, i);
      options.sampler.sample(phi, region, rng, X0.col(static_cast<Eigen::Index>(i)).data());
    });
    std::size_t near_boundary = 0;
    for (Eigen::Index i = 0; i < X0.cols(); ++i)
      near_boundary += phi.value(X0.col(i).data()) >= -options.sampler.delta ? 1 : 0;
    ob.evidence["boundary_samples"] = near_boundary;
    const double thr = options.threshold;
    const Event ev{"phi > 0", [&phi, thr](double, const double* x) { return phi.value(x) - thr; },
                   EventDirection::kRising};
    trajectory_claim(
        ob, loop, X0, ev, options,
        [&](const TrajectoryResult& r) {
          return "trajectory left {phi <= 0} at t = " + fmt(r.t_end) + " (phi crosses " + fmt(thr) + " upward at " +
                 fmt_state(r.x_end) + ")";
        },
        [&](const TrajectoryResult& r) { return phi.value(r.x_end.data()); });
  } catch (const NumericalError& e) {
    ob.status = ObligationStatus::kInconclusive;
    ob.message = e.what();
  }
  return finish(ob, clock);
}

Obligation check_unsafe_avoidance(const ClosedLoop& loop, const Set& initial_set, const Set& unsafe_set,
                                  const InvarianceOptions& options) {
  Stopwatch clock;
  options.sampling.validate("check_unsafe_avoidance");
  const int n = loop.state_dimension();
  require(initial_set.dimension() == n && unsafe_set.dimension() == n,
          "check_unsafe_avoidance: the sets must have the loop's state dimension");
  Obligation ob;
  ob.name = "unsafe_avoidance";
  ob.settings = integration_settings(options);
  ob.evidence["unsafe_set"] = unsafe_set.to_json();
  try {
    const Eigen::MatrixXd X0 = sample_set(initial_set, options.sampling.samples, options.sampling.seed);
    const Event ev{"entered the unsafe set", [&unsafe_set](double, const double* x) { return unsafe_set.margin(x); },
                   EventDirection::kRising};
    trajectory_claim(
        ob, loop, X0, ev, options,
        [&](const TrajectoryResult& r) {
          return "trajectory reached the unsafe set at " + fmt_state(r.x_end) + " at t = " + fmt(r.t_end);
        },
        [&](const TrajectoryResult& r) { return unsafe_set.margin(r.x_end.data()); });
  } catch (const NumericalError& e) {
    ob.status = ObligationStatus::kInconclusive;
    ob.message = e.what();
  }
  return finish(ob, clock);
}

// --- safety_feasibility ----------------------------------------------------------------------------------------

Obligation check_safety_feasibility(const ControlAffineModel& model, const ScalarFunction& phi, const Set& region,
                                    const Eigen::Ref<const Eigen::VectorXd>& u_lower,
                                    const Eigen::Ref<const Eigen::VectorXd>& u_upper,
                                    const FeasibilityOptions& options) {
  Stopwatch clock;
  options.sampling.validate("check_safety_feasibility");
  const int n = model.n, m = model.m;
  require(n >= 1 && m >= 1 && static_cast<bool>(model.eval), "check_safety_feasibility: invalid control-affine model");
  require(phi.dimension == n && region.dimension() == n, "check_safety_feasibility: dimension mismatch");
  require(u_lower.size() == m && u_upper.size() == m, "check_safety_feasibility: input limits must have size m");
  Obligation ob;
  ob.name = "safety_feasibility";
  ob.settings = options.sampling.to_json();
  ob.settings["eta"] = options.eta;
  ob.settings["delta"] = options.sampler.delta;
  ob.settings["u_lower"] = vector_to_json(u_lower);
  ob.settings["u_upper"] = vector_to_json(u_upper);
  // The bound holds over the set the states were drawn from: uniform on the band through an exact cover, or, without
  // one, the sampler's boundary-biased draws (no uniform distribution on a stated set).
  ob.settings["sampled_set"] =
      options.sampler.cover ? Json{{"kind", "uniform on {-delta <= phi <= 0} within the region (exact cover)"},
                                   {"cover", options.sampler.cover->to_json()}}
                            : Json{{"kind", "boundary-biased draws near {phi = 0} (level projection): not i.i.d. "
                                            "uniform on a stated set"}};
  try {
    const std::size_t N = options.sampling.samples;
    Eigen::MatrixXd X(n, static_cast<Eigen::Index>(N));
    std::vector<double> slack(N);
    parallel_for(N, options.sampling.threads, {}, [&](int, std::size_t i) {
      Rng rng = sample_stream(options.sampling.seed, i);
      double* x = X.col(static_cast<Eigen::Index>(i)).data();
      options.sampler.sample(phi, region, rng, x);
      Eigen::VectorXd f(n), grad(n);
      Eigen::MatrixXd g(n, m);
      model.eval(x, f.data(), g.data());
      phi.grad(x, grad.data());
      const SafeControlHalfSpace h = safe_control_halfspace(grad, f, g, options.eta);
      slack[i] = halfspace_feasibility(h, u_lower, u_upper).slack;
    });
    std::size_t passed = 0;
    std::optional<std::size_t> first_bad;
    double min_slack = std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i < N; ++i) {
      min_slack = std::min(min_slack, slack[i]);
      if (slack[i] >= 0.0) ++passed;
      else if (!first_bad) first_bad = i;
    }
    const SampleStatistics st = make_statistics(N, passed, options.sampling.seed, options.sampling.beta);
    ob.evidence = Json{{"statistics", st.to_json()}, {"min_slack", number(min_slack)}};
    if (first_bad) {
      const Eigen::VectorXd x = X.col(static_cast<Eigen::Index>(*first_bad));
      ob.status = ObligationStatus::kRefuted;
      ob.counterexample = make_cex(x, 0.0, slack[*first_bad],
                                   "no input within the limits achieves phi_dot <= -eta (slack " +
                                       fmt(slack[*first_bad]) + ")");
      ob.message = "sample " + std::to_string(*first_bad) + " at " + fmt_state(x) + ": " + ob.counterexample->what;
    } else {
      ob.status = ObligationStatus::kCertified;
      ob.message = "safe control set non-empty at all " + std::to_string(N) + " boundary samples (smallest slack " +
                   fmt(min_slack) + ", epsilon " + fmt(st.epsilon) + ")";
    }
    require_informative_bound(ob, st);
  } catch (const NumericalError& e) {
    ob.status = ObligationStatus::kInconclusive;
    ob.message = e.what();
  }
  return finish(ob, clock);
}

// --- interface -------------------------------------------------------------------------------------------------

Obligation check_interface(const std::vector<PortWiring>& ports, const std::vector<ConverterCheck>& converters) {
  Stopwatch clock;
  Obligation ob;
  ob.name = "interface";
  Json port_list = Json::array(), conv_list = Json::array();
  std::string failure;
  std::optional<Counterexample> cex;
  auto shape = [](Eigen::Index r, Eigen::Index c) { return std::to_string(r) + " x " + std::to_string(c); };
  for (const PortWiring& p : ports) {
    std::string problem;
    if (!p.wired) problem = "not wired";
    else if (p.actual_rows != p.expected_rows || p.actual_cols != p.expected_cols)
      problem = "shape " + shape(p.actual_rows, p.actual_cols) + ", expected " + shape(p.expected_rows, p.expected_cols);
    port_list.push_back(Json{{"port", p.port}, {"ok", problem.empty()}, {"problem", problem}});
    if (!problem.empty() && failure.empty()) failure = "port " + p.port + ": " + problem;
  }
  for (const ConverterCheck& c : converters) {
    require(static_cast<bool>(c.evaluate), "check_interface: converter " + c.name + " has no callable");
    std::string problem;
    std::size_t evaluated = 0;
    for (std::size_t k = 0; k < c.inputs.size() && problem.empty(); ++k) {
      try {
        const Eigen::MatrixXd y = c.evaluate(c.inputs[k]);
        ++evaluated;
        if (y.rows() != c.rows || y.cols() != c.cols)
          problem = "output shape " + shape(y.rows(), y.cols()) + ", expected " + shape(c.rows, c.cols);
        else if (!y.allFinite())
          problem = "non-finite output";
      } catch (const std::exception& e) {
        problem = std::string("evaluation failed: ") + e.what();
      }
      if (!problem.empty()) {
        problem += " on sample input " + std::to_string(k);
        if (!cex) cex = make_cex(c.inputs[k], 0.0, NAN, "converter " + c.name + ": " + problem);
      }
    }
    conv_list.push_back(Json{{"converter", c.name}, {"ok", problem.empty()}, {"inputs_evaluated", evaluated},
                             {"problem", problem}});
    if (!problem.empty() && failure.empty()) failure = "converter " + c.name + ": " + problem;
  }
  ob.evidence = Json{{"ports", port_list}, {"converters", conv_list}};
  ob.settings = Json{{"ports", ports.size()}, {"converters", converters.size()}};
  if (failure.empty()) {
    ob.status = ObligationStatus::kCertified;
    ob.message = "all " + std::to_string(ports.size()) + " ports wired with the right shapes; " +
                 std::to_string(converters.size()) + " converters evaluate with the right shapes and finite values";
  } else {
    ob.status = ObligationStatus::kRefuted;
    ob.message = failure;
    ob.counterexample = cex;
  }
  return finish(ob, clock);
}

}  // namespace mcv::verify
