#pragma once
// Ensemble integration of closed loops with CVODE (SUNDIALS 6.4), with exact event timing by root finding.
//
// One CVODE memory per worker thread, created once and reused for every trajectory through CVodeReInit.
// Methods: Adams-Moulton with a fixed-point nonlinear solver (non-stiff loops, no Jacobian), or BDF with Newton
// and a dense (LAPACK-free SUNDIALS dense) or KLU sparse (SuiteSparse) linear solver for stiff loops.
// Events are scalar functions g(t, x) of the state; an event occurs at the first time at which g > 0 (kRising)
// or g < 0 (kFalling), located by CVodeRootInit to CVODE's root tolerance (about 100 * unit roundoff * max(|t|,
// |h|) in time). An event already active at the initial state, or at a control tick, fires at that time.
// Time models (closed_loop.h): continuous loops are integrated in one piece; sampled-data loops period by period
// with u held (the controller is re-evaluated at each tick and CVODE is re-initialised there, because the
// right-hand side jumps); discrete loops are iterated, with events checked after every step.
// Threads: samples are handed out by an atomic counter and results stored by sample index; each sample's
// computation depends only on its initial state, so results are bitwise identical for any thread count.

#include <Eigen/Dense>
#include <cstddef>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "verify/closed_loop.h"

namespace mcv::verify {

enum class IntegratorMethod { kAdams, kBdfDense, kBdfKlu };
const char* to_string(IntegratorMethod m);  // "adams", "bdf_dense", "bdf_klu"
// Parses the names above; throws InputError naming `where` otherwise.
IntegratorMethod integrator_method_from_string(const std::string& s, const std::string& where);

struct IntegratorOptions {
  IntegratorMethod method = IntegratorMethod::kAdams;
  double rtol = 1e-6;       // relative tolerance (CVodeSStolerances)
  double atol = 1e-9;       // absolute tolerance
  long max_steps = 500000;  // internal steps allowed per output interval (CVodeSetMaxNumSteps)
  double max_step = 0.0;    // largest step; 0 = unlimited
  int max_order = 0;        // 0 = CVODE default (12 Adams, 5 BDF)
  // Throws InputError naming the offending option when not valid (tolerances > 0 and finite, ...).
  void validate() const;
};

// SUNDIALS CVODE return codes as an enum with readable text.
enum class CvodeCode {
  kSuccess,
  kTooMuchWork,       // CV_TOO_MUCH_WORK: max_steps reached
  kTooMuchAccuracy,   // CV_TOO_MUCH_ACC
  kErrorTestFailure,  // CV_ERR_FAILURE
  kConvergenceFailure,
  kLinearSetupFailure,
  kLinearSolveFailure,
  kRhsFailure,        // the right-hand side failed unrecoverably or returned non-finite values repeatedly
  kRootFunctionFailure,
  kIllegalInput,
  kTooClose,
  kMemoryFailure,
  kOther,
};
CvodeCode cvode_code_from_flag(int flag);
const char* to_string(CvodeCode c);  // e.g. "too much work (max_steps internal steps taken)"

enum class EventDirection { kRising, kFalling };

// g must be a pure, re-entrant function (it is shared by all workers).
struct Event {
  std::string name;
  std::function<double(double t, const double* x)> g;
  EventDirection direction = EventDirection::kRising;
};

enum class TrajectoryStatus { kCompleted, kEvent, kFailed, kSkipped };
const char* to_string(TrajectoryStatus s);  // "completed", "event", "failed", "skipped"

struct TrajectoryResult {
  TrajectoryStatus status = TrajectoryStatus::kSkipped;
  double t_end = 0.0;          // time reached: the final time, the event time, or the failure time
  Eigen::VectorXd x_end;       // state at t_end (n)
  int event = -1;              // index into the event list when status == kEvent
  double event_value = 0.0;    // g(t_end, x_end) of that event (about 0 at a root)
  CvodeCode code = CvodeCode::kSuccess;
  std::string message;         // failure text when status == kFailed
  long steps = 0;              // internal steps (or map iterations for discrete loops)
  long rhs_evals = 0;
  Eigen::MatrixXd recorded;    // n x record_times.size(): states at the requested times; NaN after t_end
};

// Integrates single trajectories of one loop instance; owns one CVODE memory, reused across run() calls.
// Not thread-safe: one per worker. `loop` must outlive the integrator; `events` are copied.
class TrajectoryIntegrator {
 public:
  TrajectoryIntegrator(ClosedLoop& loop, const std::vector<Event>& events, const IntegratorOptions& options);
  ~TrajectoryIntegrator();
  TrajectoryIntegrator(const TrajectoryIntegrator&) = delete;
  TrajectoryIntegrator& operator=(const TrajectoryIntegrator&) = delete;

  // Integrates from (t0, x0) to t_final (> t0), stopping at the first event. record_times must be sorted and
  // within [t0, t_final]. Throws InputError on a wrong-sized x0 or bad times; numerical outcomes are statuses.
  TrajectoryResult run(const Eigen::Ref<const Eigen::VectorXd>& x0, double t0, double t_final,
                       const std::vector<double>& record_times = {});

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

struct EnsembleOptions {
  IntegratorOptions integrator;
  double t0 = 0.0;
  double horizon = 10.0;   // each trajectory runs over [t0, t0 + horizon]
  int threads = 1;         // worker threads; 0 = hardware concurrency
  // Early exit: once sample i has an event, samples with larger index are not started; in the result every
  // sample after the lowest-index event is marked kSkipped, so the outcome does not depend on the timing.
  bool stop_at_first_event = false;
  std::vector<double> record_times;  // absolute times, sorted, within [t0, t0 + horizon]
};

struct EnsembleResult {
  std::vector<TrajectoryResult> trajectories;  // by sample index
  std::optional<std::size_t> first_event;      // lowest sample index with an event
  std::optional<std::size_t> first_failure;    // lowest sample index whose integration failed
  std::size_t completed = 0, events = 0, failed = 0, skipped = 0;
  long total_steps = 0, total_rhs_evals = 0;
  int threads = 1;
  double seconds = 0.0;
};

// Integrates one trajectory per column of initial_states (n x N). loop.clone() is called once per worker.
EnsembleResult integrate_ensemble(const ClosedLoop& loop, const Eigen::Ref<const Eigen::MatrixXd>& initial_states,
                                  const std::vector<Event>& events, const EnsembleOptions& options);

// Runs body(worker, index) for index in [0, count) on `threads` workers (0 = hardware concurrency) with an
// atomic counter; worker is in [0, number of workers). init(worker) runs on the calling thread before start,
// once per worker, and returns nothing (use it to create per-worker state). If bodies throw, the exception of
// the lowest index is rethrown after all workers stop. Returns the number of workers used.
int parallel_for(std::size_t count, int threads, const std::function<void(int worker)>& init,
                 const std::function<void(int worker, std::size_t index)>& body,
                 const std::function<bool(std::size_t index)>& skip = {});

// Number of workers for a request (0 = hardware concurrency, at least 1, at most count when count > 0).
int resolve_threads(int requested, std::size_t count);

}  // namespace mcv::verify
