#include "verify/ensemble.h"

#include <cvodes/cvodes.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunlinsol/sunlinsol_klu.h>
#include <sunmatrix/sunmatrix_dense.h>
#include <sunmatrix/sunmatrix_sparse.h>
#include <sunnonlinsol/sunnonlinsol_fixedpoint.h>

#include <dlfcn.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <exception>
#include <limits>
#include <thread>

#include "core/error.h"
#include "core/format.h"
#include "core/interrupt.h"
#include "core/suggest.h"

namespace mcv::verify {

namespace {
// A failed integration whose state grew by more than this factor (over max(1, |x0|), infinity norms) is described
// as a possible finite escape time: no physical closed loop of ours moves over eight orders of magnitude.
constexpr double kEscapeGrowth = 1e8;
}  // namespace

// libSimTKmath (Simbody 3.7) embeds and exports an old SUNDIALS NVector under the same names. When an executable
// lists Simbody's libraries before SUNDIALS', the dynamic linker binds N_VNew_Serial and friends to SimTK's copy and
// CVODE 6 crashes on the foreign vectors (the root CMakeLists.txt links SUNDIALS first in every executable).
// Checked once: a wrong binding is refused with an explanation instead of a crash.
void check_sundials_binding() {
  static const std::string problem = [] {
    Dl_info a{}, b{};
    if (!dladdr(reinterpret_cast<void*>(&N_VNew_Serial), &a) || !dladdr(reinterpret_cast<void*>(&CVodeCreate), &b) ||
        !a.dli_fname || !b.dli_fname)
      return std::string();
    const std::string nvec = a.dli_fname;
    if (nvec.find("SimTK") == std::string::npos) return std::string();
    return "SUNDIALS' N_VNew_Serial is bound to " + nvec + " (Simbody's embedded, older NVector) instead of the "
           "library of CVodeCreate (" + b.dli_fname + "): link the SUNDIALS libraries before Simbody's "
           "(mcverify_executable in CMakeLists.txt)";
  }();
  if (!problem.empty()) throw NumericalError(problem);
}

const char* to_string(IntegratorMethod m) {
  switch (m) {
    case IntegratorMethod::kAdams: return "adams";
    case IntegratorMethod::kBdfDense: return "bdf_dense";
    case IntegratorMethod::kBdfKlu: return "bdf_klu";
  }
  return "unknown";
}

IntegratorMethod integrator_method_from_string(const std::string& s, const std::string& where) {
  if (s == "adams") return IntegratorMethod::kAdams;
  if (s == "bdf_dense" || s == "bdf") return IntegratorMethod::kBdfDense;
  if (s == "bdf_klu") return IntegratorMethod::kBdfKlu;
  const std::string hint = did_you_mean(s, {"adams", "bdf_dense", "bdf_klu"});
  throw InputError(where + ": unknown integrator method \"" + s + "\"" + (hint.empty() ? "" : "; " + hint) +
                   " (expected adams, bdf_dense or bdf_klu)");
}

void IntegratorOptions::validate() const {
  require(std::isfinite(rtol) && rtol > 0.0, "integrator option rtol: must be finite and > 0");
  require(std::isfinite(atol) && atol > 0.0, "integrator option atol: must be finite and > 0");
  require(max_steps >= 1, "integrator option max_steps: must be >= 1");
  require(std::isfinite(max_step) && max_step >= 0.0, "integrator option max_step: must be finite and >= 0");
  require(max_order >= 0 && max_order <= 12, "integrator option max_order: must be in [0, 12]");
}

CvodeCode cvode_code_from_flag(int flag) {
  switch (flag) {
    case CV_SUCCESS:
    case CV_TSTOP_RETURN:
    case CV_ROOT_RETURN: return CvodeCode::kSuccess;
    case CV_TOO_MUCH_WORK: return CvodeCode::kTooMuchWork;
    case CV_TOO_MUCH_ACC: return CvodeCode::kTooMuchAccuracy;
    case CV_ERR_FAILURE: return CvodeCode::kErrorTestFailure;
    case CV_CONV_FAILURE: return CvodeCode::kConvergenceFailure;
    case CV_LSETUP_FAIL: return CvodeCode::kLinearSetupFailure;
    case CV_LSOLVE_FAIL: return CvodeCode::kLinearSolveFailure;
    case CV_RHSFUNC_FAIL:
    case CV_FIRST_RHSFUNC_ERR:
    case CV_REPTD_RHSFUNC_ERR:
    case CV_UNREC_RHSFUNC_ERR: return CvodeCode::kRhsFailure;
    case CV_RTFUNC_FAIL: return CvodeCode::kRootFunctionFailure;
    case CV_ILL_INPUT: return CvodeCode::kIllegalInput;
    case CV_TOO_CLOSE: return CvodeCode::kTooClose;
    case CV_MEM_FAIL:
    case CV_MEM_NULL: return CvodeCode::kMemoryFailure;
    default: return CvodeCode::kOther;
  }
}

const char* to_string(CvodeCode c) {
  switch (c) {
    case CvodeCode::kSuccess: return "success";
    case CvodeCode::kTooMuchWork: return "too much work (max_steps internal steps taken before the output time)";
    case CvodeCode::kTooMuchAccuracy: return "too much accuracy requested (tolerances below machine precision)";
    case CvodeCode::kErrorTestFailure: return "repeated error-test failures (step size at its minimum)";
    case CvodeCode::kConvergenceFailure: return "repeated nonlinear-solver convergence failures";
    case CvodeCode::kLinearSetupFailure: return "linear solver setup failed";
    case CvodeCode::kLinearSolveFailure: return "linear solve failed";
    case CvodeCode::kRhsFailure: return "right-hand side failed or returned non-finite values";
    case CvodeCode::kRootFunctionFailure: return "event function failed or returned a non-finite value";
    case CvodeCode::kIllegalInput: return "illegal input to CVODE";
    case CvodeCode::kTooClose: return "initial and final times too close";
    case CvodeCode::kMemoryFailure: return "CVODE memory failure";
    case CvodeCode::kOther: return "other CVODE failure";
  }
  return "unknown";
}

const char* to_string(TrajectoryStatus s) {
  switch (s) {
    case TrajectoryStatus::kCompleted: return "completed";
    case TrajectoryStatus::kEvent: return "event";
    case TrajectoryStatus::kFailed: return "failed";
    case TrajectoryStatus::kSkipped: return "skipped";
  }
  return "unknown";
}

struct TrajectoryIntegrator::Impl {
  ClosedLoop& loop;
  std::vector<Event> events;  // copied: callers may pass temporaries
  IntegratorOptions opt;
  int n = 0, m = 0;
  TimeModel model;

  SUNContext ctx = nullptr;
  void* mem = nullptr;
  N_Vector y = nullptr;
  SUNMatrix A = nullptr;
  SUNLinearSolver LS = nullptr;
  SUNNonlinearSolver NLS = nullptr;

  std::vector<double> u;            // held input (sampled-data)
  std::vector<int> rootdir, rootsfound;
  std::string cvode_message;        // last message from CVODE's error handler
  std::string callback_error;       // exception text from a user callback
  bool nonfinite_seen = false;      // an rhs evaluation of this segment at a finite state returned non-finite ...
  double nonfinite_t = 0.0;         // ... the last one at this time and state
  std::vector<double> nonfinite_x;
  Eigen::MatrixXd J;                // dense Jacobian scratch (KLU path)
  Eigen::VectorXd fd_x, fd_f;       // finite-difference scratch

  Impl(ClosedLoop& l, const std::vector<Event>& e, const IntegratorOptions& o)
      : loop(l), events(e), opt(o), n(l.state_dimension()), m(l.input_dimension()), model(l.time_model()) {}

  ~Impl() {
    if (mem) CVodeFree(&mem);
    if (LS) SUNLinSolFree(LS);
    if (NLS) SUNNonlinSolFree(NLS);
    if (A) SUNMatDestroy(A);
    if (y) N_VDestroy(y);
    if (ctx) SUNContext_Free(&ctx);
  }

  static int rhs_cb(realtype t, N_Vector yv, N_Vector ydot, void* ud) {
    auto* s = static_cast<Impl*>(ud);
    if (interrupt_requested()) return -1;  // unrecoverable: CVode returns and run() throws Interrupted
    const double* x = N_VGetArrayPointer(yv);
    double* xd = N_VGetArrayPointer(ydot);
    try {
      s->loop.rhs(t, x, s->m > 0 ? s->u.data() : nullptr, xd);
    } catch (const std::exception& e) {
      s->callback_error = e.what();
      return -1;
    }
    for (int i = 0; i < s->n; ++i)
      if (!std::isfinite(xd[i])) {
        // Recorded only from a finite state: a non-finite state is a consequence (CVODE's iterations), not a cause.
        if (std::all_of(x, x + s->n, [](double v) { return std::isfinite(v); })) {
          s->nonfinite_seen = true;
          s->nonfinite_t = t;
          s->nonfinite_x.assign(x, x + s->n);
        }
        return 1;  // recoverable: CVODE retries with a smaller step
      }
    return 0;
  }

  static int root_cb(realtype t, N_Vector yv, realtype* gout, void* ud) {
    auto* s = static_cast<Impl*>(ud);
    const double* x = N_VGetArrayPointer(yv);
    try {
      for (std::size_t j = 0; j < s->events.size(); ++j) {
        gout[j] = s->events[j].g(t, x);
        if (!std::isfinite(gout[j])) {
          s->callback_error = "event \"" + s->events[j].name + "\" returned a non-finite value";
          return -1;
        }
      }
    } catch (const std::exception& e) {
      s->callback_error = e.what();
      return -1;
    }
    return 0;
  }

  // Dense Jacobian of rhs at x into J: analytic when the loop has one, else forward differences from fy.
  void dense_jacobian(double t, const double* x, const double* fy) {
    const double* up = m > 0 ? u.data() : nullptr;
    if (loop.has_jacobian()) {
      loop.jacobian(t, x, up, J.data());
      return;
    }
    fd_x = Eigen::Map<const Eigen::VectorXd>(x, n);
    const double sqrt_eps = std::sqrt(std::numeric_limits<double>::epsilon());
    for (int j = 0; j < n; ++j) {
      const double xj = fd_x[j];
      const double h = sqrt_eps * std::max(1.0, std::abs(xj));
      fd_x[j] = xj + h;
      loop.rhs(t, fd_x.data(), up, fd_f.data());
      J.col(j) = (fd_f - Eigen::Map<const Eigen::VectorXd>(fy, n)) / h;
      fd_x[j] = xj;
    }
  }

  static int jac_cb(realtype t, N_Vector yv, N_Vector fy, SUNMatrix Jm, void* ud, N_Vector, N_Vector, N_Vector) {
    auto* s = static_cast<Impl*>(ud);
    try {
      if (SUNMatGetID(Jm) == SUNMATRIX_DENSE) {
        s->loop.jacobian(t, N_VGetArrayPointer(yv), s->m > 0 ? s->u.data() : nullptr, SUNDenseMatrix_Data(Jm));
        return 0;
      }
      s->dense_jacobian(t, N_VGetArrayPointer(yv), N_VGetArrayPointer(fy));
      // Full pattern in compressed sparse columns: the structure never changes, so KLU's symbolic analysis
      // is reused across Newton iterations and trajectories.
      sunindextype* colptr = SUNSparseMatrix_IndexPointers(Jm);
      sunindextype* rowind = SUNSparseMatrix_IndexValues(Jm);
      double* data = SUNSparseMatrix_Data(Jm);
      sunindextype k = 0;
      for (int j = 0; j < s->n; ++j) {
        colptr[j] = k;
        for (int i = 0; i < s->n; ++i, ++k) {
          rowind[k] = i;
          data[k] = s->J(i, j);
        }
      }
      colptr[s->n] = k;
    } catch (const std::exception& e) {
      s->callback_error = e.what();
      return -1;
    }
    return s->J.allFinite() ? 0 : 1;
  }

  static void err_cb(int, const char* module, const char* function, char* msg, void* ud) {
    auto* s = static_cast<Impl*>(ud);
    s->cvode_message = std::string(module ? module : "CVODE") + "." + (function ? function : "") + ": " +
                       (msg ? msg : "");
  }

  void check(int flag, const char* what) {
    if (flag < 0) throw NumericalError(std::string("CVODE setup failed in ") + what + ": " + cvode_message);
  }

  void setup() {
    opt.validate();
    check_sundials_binding();
    u.assign(static_cast<std::size_t>(std::max(m, 0)), 0.0);
    if (model == TimeModel::kDiscrete) return;
    if (SUNContext_Create(nullptr, &ctx) != 0) throw NumericalError("SUNContext_Create failed");
    y = N_VNew_Serial(n, ctx);
    if (!y) throw NumericalError("N_VNew_Serial failed");
    N_VConst(0.0, y);
    mem = CVodeCreate(opt.method == IntegratorMethod::kAdams ? CV_ADAMS : CV_BDF, ctx);
    if (!mem) throw NumericalError("CVodeCreate failed");
    check(CVodeSetErrHandlerFn(mem, err_cb, this), "CVodeSetErrHandlerFn");
    check(CVodeInit(mem, rhs_cb, 0.0, y), "CVodeInit");
    check(CVodeSStolerances(mem, opt.rtol, opt.atol), "CVodeSStolerances");
    check(CVodeSetUserData(mem, this), "CVodeSetUserData");
    check(CVodeSetMaxNumSteps(mem, opt.max_steps), "CVodeSetMaxNumSteps");
    if (opt.max_step > 0.0) check(CVodeSetMaxStep(mem, opt.max_step), "CVodeSetMaxStep");
    if (opt.max_order > 0) check(CVodeSetMaxOrd(mem, opt.max_order), "CVodeSetMaxOrd");
    switch (opt.method) {
      case IntegratorMethod::kAdams:
        NLS = SUNNonlinSol_FixedPoint(y, 0, ctx);
        if (!NLS) throw NumericalError("SUNNonlinSol_FixedPoint failed");
        check(CVodeSetNonlinearSolver(mem, NLS), "CVodeSetNonlinearSolver");
        break;
      case IntegratorMethod::kBdfDense:
        A = SUNDenseMatrix(n, n, ctx);
        LS = SUNLinSol_Dense(y, A, ctx);
        if (!A || !LS) throw NumericalError("SUNDIALS dense linear solver creation failed");
        check(CVodeSetLinearSolver(mem, LS, A), "CVodeSetLinearSolver");
        if (loop.has_jacobian()) check(CVodeSetJacFn(mem, jac_cb), "CVodeSetJacFn");
        break;
      case IntegratorMethod::kBdfKlu:
        A = SUNSparseMatrix(n, n, static_cast<sunindextype>(n) * n, CSC_MAT, ctx);
        LS = SUNLinSol_KLU(y, A, ctx);
        if (!A || !LS) throw NumericalError("SUNDIALS KLU linear solver creation failed");
        check(CVodeSetLinearSolver(mem, LS, A), "CVodeSetLinearSolver");
        check(CVodeSetJacFn(mem, jac_cb), "CVodeSetJacFn");
        J.setZero(n, n);
        fd_x.setZero(n);
        fd_f.setZero(n);
        break;
    }
    if (!events.empty()) {
      rootdir.resize(events.size());
      rootsfound.resize(events.size());
      for (std::size_t j = 0; j < events.size(); ++j)
        rootdir[j] = events[j].direction == EventDirection::kRising ? 1 : -1;
      check(CVodeRootInit(mem, static_cast<int>(events.size()), root_cb), "CVodeRootInit");
      check(CVodeSetRootDirection(mem, rootdir.data()), "CVodeSetRootDirection");
      check(CVodeSetNoInactiveRootWarn(mem), "CVodeSetNoInactiveRootWarn");
    }
  }

  // Where a failed integration went wrong, for its message: the last non-finite evaluation with the loop's
  // explanation (which expression, at which state), or a state that grew without bound (a finite escape time).
  std::string diagnosis(const Eigen::Ref<const Eigen::VectorXd>& x0, const Eigen::VectorXd& x_end, double t_end) {
    std::string out;
    Eigen::VectorXd at = x_end;
    if (nonfinite_seen) {
      at = Eigen::Map<const Eigen::VectorXd>(nonfinite_x.data(), n);
      const std::string why = loop.explain_nonfinite(nonfinite_t, nonfinite_x.data(), m > 0 ? u.data() : nullptr);
      out = "; the right-hand side was not finite at t = " + format_number(nonfinite_t) + ", x = " + format_vector(at) +
            (why.empty() ? "" : ": " + why);
    } else {
      out = "; at t = " + format_number(t_end) + " the state is x = " + format_vector(x_end);
    }
    const double start = x0.lpNorm<Eigen::Infinity>(), end = at.lpNorm<Eigen::Infinity>();
    if (end > kEscapeGrowth * std::max(1.0, start))
      out += " (|x| grew from " + format_number(start) + " to " + format_number(end) +
             ": the solution may escape to infinity in finite time)";
    return out;
  }

  // Explains a non-finite controller or next-state value at (t, x) for its message.
  std::string explain(const char* what, double t, const Eigen::VectorXd& x) {
    const std::string why = loop.explain_nonfinite(t, x.data(), nullptr);
    return std::string(what) + " at t = " + format_number(t) + ", x = " + format_vector(x) + (why.empty() ? "" : ": " + why);
  }

  // Index of the first event active at (t, x), -1 when none; throws on a non-finite event value.
  int active_event(double t, const double* x, double* value) const {
    for (std::size_t j = 0; j < events.size(); ++j) {
      const double g = events[j].g(t, x);
      if (!std::isfinite(g)) throw NumericalError("event \"" + events[j].name + "\" returned a non-finite value");
      const bool active = events[j].direction == EventDirection::kRising ? g > 0.0 : g < 0.0;
      if (active) {
        *value = g;
        return static_cast<int>(j);
      }
    }
    return -1;
  }
};

TrajectoryIntegrator::TrajectoryIntegrator(ClosedLoop& loop, const std::vector<Event>& events,
                                           const IntegratorOptions& options)
    : impl_(std::make_unique<Impl>(loop, events, options)) {
  require(impl_->n >= 1, "TrajectoryIntegrator: loop has state dimension < 1");
  if (impl_->model == TimeModel::kSampledData)
    require(impl_->m >= 1 && std::isfinite(loop.period()) && loop.period() > 0.0,
            "TrajectoryIntegrator: a sampled-data loop needs input dimension >= 1 and a period > 0");
  if (impl_->model == TimeModel::kDiscrete)
    require(std::isfinite(loop.period()) && loop.period() > 0.0,
            "TrajectoryIntegrator: a discrete loop needs a step time > 0");
  for (const Event& e : events) require(static_cast<bool>(e.g), "TrajectoryIntegrator: event \"" + e.name + "\" is empty");
  impl_->setup();
}

TrajectoryIntegrator::~TrajectoryIntegrator() = default;

TrajectoryResult TrajectoryIntegrator::run(const Eigen::Ref<const Eigen::VectorXd>& x0, double t0, double t_final,
                                           const std::vector<double>& record_times) {
  Impl& s = *impl_;
  const int n = s.n;
  require(x0.size() == n, "TrajectoryIntegrator::run: x0 has size " + std::to_string(x0.size()) + ", expected " +
                              std::to_string(n));
  require(std::isfinite(t0) && std::isfinite(t_final) && t_final > t0,
          "TrajectoryIntegrator::run: need finite t0 < t_final");
  require(std::is_sorted(record_times.begin(), record_times.end()) &&
              (record_times.empty() || (record_times.front() >= t0 && record_times.back() <= t_final)),
          "TrajectoryIntegrator::run: record_times must be sorted and within [t0, t_final]");

  TrajectoryResult r;
  r.x_end = x0;
  r.t_end = t0;
  r.recorded.setConstant(n, static_cast<Eigen::Index>(record_times.size()),
                         std::numeric_limits<double>::quiet_NaN());
  std::size_t rec = 0;
  auto record_until = [&](double t, const Eigen::VectorXd& x) {
    while (rec < record_times.size() && record_times[rec] <= t) r.recorded.col(static_cast<Eigen::Index>(rec++)) = x;
  };
  auto fail = [&](CvodeCode code, const std::string& msg, double t) {
    r.status = TrajectoryStatus::kFailed;
    r.code = code;
    r.message = msg;
    r.t_end = t;
    return r;
  };
  auto event_at = [&](int e, double value, double t) {
    r.status = TrajectoryStatus::kEvent;
    r.event = e;
    r.event_value = value;
    r.t_end = t;
    return r;
  };

  Eigen::VectorXd x = x0;
  double g = 0.0;
  record_until(t0, x);
  try {
    if (!x.allFinite()) return fail(CvodeCode::kIllegalInput, "initial state is not finite", t0);
    const int e0 = s.active_event(t0, x.data(), &g);
    if (e0 >= 0) return event_at(e0, g, t0);

    const double T = s.loop.period();
    if (s.model == TimeModel::kDiscrete) {
      const long steps = static_cast<long>(std::floor((t_final - t0) / T + 1e-9));
      Eigen::VectorXd xn(n);
      for (long j = 1; j <= steps; ++j) {
        const double tj = t0 + static_cast<double>(j) * T;
        check_interrupted("the iteration of a discrete loop");
        s.loop.step(t0 + static_cast<double>(j - 1) * T, x.data(), xn.data());
        ++r.steps;
        if (!xn.allFinite())
          return fail(CvodeCode::kRhsFailure, s.explain("next-state map returned non-finite values", tj - T, x), tj);
        x.swap(xn);
        r.x_end = x;
        r.t_end = tj;
        record_until(tj, x);
        const int e = s.active_event(tj, x.data(), &g);
        if (e >= 0) return event_at(e, g, tj);
      }
      record_until(t_final, x);
      r.status = TrajectoryStatus::kCompleted;
      return r;
    }

    const bool sampled = s.model == TimeModel::kSampledData;
    const long segments = sampled ? static_cast<long>(std::ceil((t_final - t0) / T - 1e-9)) : 1;
    double* yd = N_VGetArrayPointer(s.y);
    for (long j = 0; j < segments; ++j) {
      const double a = sampled ? t0 + static_cast<double>(j) * T : t0;
      const double b = sampled ? std::min(t0 + static_cast<double>(j + 1) * T, t_final) : t_final;
      if (b <= a) break;
      if (sampled) {
        s.loop.control(a, x.data(), s.u.data());
        for (double ui : s.u)
          if (!std::isfinite(ui))
            return fail(CvodeCode::kRhsFailure, s.explain("controller returned non-finite values", a, x), a);
        if (j > 0) {
          const int e = s.active_event(a, x.data(), &g);
          if (e >= 0) return event_at(e, g, a);
        }
      }
      Eigen::Map<Eigen::VectorXd>(yd, n) = x;
      s.cvode_message.clear();
      s.callback_error.clear();
      s.nonfinite_seen = false;
      int flag = CVodeReInit(s.mem, a, s.y);
      if (flag >= 0) flag = CVodeSetStopTime(s.mem, b);
      if (flag < 0) return fail(cvode_code_from_flag(flag), s.cvode_message, a);
      double tret = a;
      int outcome = 0;  // 0 running, 1 root, -1 failure
      while (tret < b) {
        const double tout = (rec < record_times.size() && record_times[rec] < b) ? record_times[rec] : b;
        flag = CVode(s.mem, tout, s.y, &tret, CV_NORMAL);
        if (flag == CV_ROOT_RETURN) {
          outcome = 1;
          break;
        }
        if (flag < 0) {
          outcome = -1;
          break;
        }
        x = Eigen::Map<const Eigen::VectorXd>(yd, n);
        record_until(tret, x);
        if (tout >= b) break;
      }
      long nst = 0, nfe = 0;
      CVodeGetNumSteps(s.mem, &nst);
      CVodeGetNumRhsEvals(s.mem, &nfe);
      r.steps += nst;
      r.rhs_evals += nfe;
      x = Eigen::Map<const Eigen::VectorXd>(yd, n);
      r.x_end = x;
      r.t_end = tret;
      if (outcome == -1) {
        check_interrupted("a CVODE integration");
        std::string msg = to_string(cvode_code_from_flag(flag));
        if (!s.callback_error.empty()) msg += ": " + s.callback_error;
        else if (!s.cvode_message.empty()) msg += ": " + s.cvode_message;
        return fail(cvode_code_from_flag(flag), msg + s.diagnosis(x0, x, tret), tret);
      }
      if (outcome == 1) {
        CVodeGetRootInfo(s.mem, s.rootsfound.data());
        for (std::size_t e = 0; e < s.events.size(); ++e) {
          if (s.rootsfound[e] != 0) {
            record_until(tret, x);
            return event_at(static_cast<int>(e), s.events[e].g(tret, x.data()), tret);
          }
        }
      }
    }
    // An event whose function touched zero exactly at a segment start is invisible to CVODE's root finder until
    // it moves away: check the end state too.
    const int e = s.active_event(r.t_end, x.data(), &g);
    if (e >= 0) return event_at(e, g, r.t_end);
  } catch (const Interrupted&) {
    throw;
  } catch (const std::exception& ex) {
    return fail(CvodeCode::kRhsFailure, ex.what(), r.t_end);
  }
  record_until(t_final, x);
  r.status = TrajectoryStatus::kCompleted;
  return r;
}

int resolve_threads(int requested, std::size_t count) {
  int w = requested > 0 ? requested : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  if (count > 0 && static_cast<std::size_t>(w) > count) w = static_cast<int>(count);
  return std::max(w, 1);
}

int parallel_for(std::size_t count, int threads, const std::function<void(int)>& init,
                 const std::function<void(int, std::size_t)>& body, const std::function<bool(std::size_t)>& skip) {
  const int w = resolve_threads(threads, count);
  if (init)
    for (int k = 0; k < w; ++k) init(k);
  std::atomic<std::size_t> next{0};
  const std::size_t none = std::numeric_limits<std::size_t>::max();
  std::vector<std::exception_ptr> errors(static_cast<std::size_t>(w));
  std::vector<std::size_t> error_index(static_cast<std::size_t>(w), none);
  const long long deadline = current_deadline();  // the caller's budget bounds its workers too
  auto work = [&](int k) {
    const InheritedDeadline inherit(deadline);
    for (;;) {
      if (interrupt_requested()) break;  // every worker stops at its next sample
      const std::size_t i = next.fetch_add(1, std::memory_order_relaxed);
      if (i >= count) break;
      if (skip && skip(i)) continue;
      try {
        body(k, i);
      } catch (...) {
        if (i < error_index[static_cast<std::size_t>(k)]) {
          errors[static_cast<std::size_t>(k)] = std::current_exception();
          error_index[static_cast<std::size_t>(k)] = i;
        }
      }
    }
  };
  if (w == 1) {
    work(0);
  } else {
    std::vector<std::thread> pool;
    pool.reserve(static_cast<std::size_t>(w));
    for (int k = 0; k < w; ++k) pool.emplace_back(work, k);
    for (auto& t : pool) t.join();
  }
  check_interrupted("a sampled computation");
  std::size_t best = none;
  std::exception_ptr first;
  for (int k = 0; k < w; ++k)
    if (error_index[static_cast<std::size_t>(k)] < best) {
      best = error_index[static_cast<std::size_t>(k)];
      first = errors[static_cast<std::size_t>(k)];
    }
  if (first) std::rethrow_exception(first);
  return w;
}

EnsembleResult integrate_ensemble(const ClosedLoop& loop, const Eigen::Ref<const Eigen::MatrixXd>& initial_states,
                                  const std::vector<Event>& events, const EnsembleOptions& options) {
  require(initial_states.rows() == loop.state_dimension(),
          "integrate_ensemble: initial_states has " + std::to_string(initial_states.rows()) +
              " rows, expected the state dimension " + std::to_string(loop.state_dimension()));
  require(std::isfinite(options.horizon) && options.horizon > 0.0, "integrate_ensemble: horizon must be > 0");
  const auto start = std::chrono::steady_clock::now();
  const std::size_t N = static_cast<std::size_t>(initial_states.cols());
  const double tf = options.t0 + options.horizon;

  EnsembleResult out;
  out.trajectories.resize(N);
  const int w = resolve_threads(options.threads, N);
  std::vector<std::unique_ptr<ClosedLoop>> loops(static_cast<std::size_t>(w));
  std::vector<std::unique_ptr<TrajectoryIntegrator>> integrators(static_cast<std::size_t>(w));
  std::atomic<std::size_t> lowest_event{std::numeric_limits<std::size_t>::max()};

  out.threads = parallel_for(
      N, w,
      [&](int k) {
        loops[static_cast<std::size_t>(k)] = loop.clone();
        integrators[static_cast<std::size_t>(k)] =
            std::make_unique<TrajectoryIntegrator>(*loops[static_cast<std::size_t>(k)], events, options.integrator);
      },
      [&](int k, std::size_t i) {
        TrajectoryResult r = integrators[static_cast<std::size_t>(k)]->run(
            initial_states.col(static_cast<Eigen::Index>(i)), options.t0, tf, options.record_times);
        if (r.status == TrajectoryStatus::kEvent && options.stop_at_first_event) {
          std::size_t cur = lowest_event.load();
          while (i < cur && !lowest_event.compare_exchange_weak(cur, i)) {
          }
        }
        out.trajectories[i] = std::move(r);
      },
      [&](std::size_t i) { return options.stop_at_first_event && i > lowest_event.load(); });

  for (std::size_t i = 0; i < N; ++i) {
    TrajectoryResult& r = out.trajectories[i];
    if (options.stop_at_first_event && out.first_event && i > *out.first_event) r = TrajectoryResult{};
    switch (r.status) {
      case TrajectoryStatus::kCompleted: ++out.completed; break;
      case TrajectoryStatus::kEvent:
        ++out.events;
        if (!out.first_event) out.first_event = i;
        break;
      case TrajectoryStatus::kFailed:
        ++out.failed;
        if (!out.first_failure) out.first_failure = i;
        break;
      case TrajectoryStatus::kSkipped: ++out.skipped; break;
    }
    out.total_steps += r.steps;
    out.total_rhs_evals += r.rhs_evals;
  }
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return out;
}

}  // namespace mcv::verify
