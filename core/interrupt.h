#pragma once
// Clean interruption by SIGINT or SIGTERM. The handler only records the signal (an atomic flag, async-signal-
// safe); long work polls check_interrupted() at safe points (dialogue turns, between obligations, per sample of
// an ensemble, per CVODE right-hand side, per control tick, per Riccati refinement step), which throws
// Interrupted; the CLI maps it to exit 130 after the writers' staging areas are removed (core/output_folder.h),
// so an interrupted command leaves its previous outputs or none. A second signal ends the process at once with
// the default action (for work that does not reach a safe point soon: one LAPACK call, one HTTP request).

#include <string>
#include <string_view>

#include "core/error.h"

namespace mcv {

// Exit code of an interrupted command: 128 + SIGINT, the shell's convention (for SIGTERM too). It extends the
// table of ExitCode (core/error.h); the Interrupted exception carries it instead of an ExitCode value.
constexpr int kInterruptedExitCode = 130;

// Work stopped at a safe point because a signal asked for it. what(): "interrupted by SIGINT during <where>".
// Deliberately outside the std::exception hierarchy: the many handlers of ordinary errors (which turn them into
// designer feedback, refuted obligations or failed trajectories) must not swallow it. It reaches the CLI's main
// (exit 130) through everything but catch (...), which only parallel_for (verify/ensemble.h) uses, to rethrow.
// Never thrown from a callback that C code (CVODE, LAPACK) calls: those return an error code instead.
class Interrupted {
 public:
  explicit Interrupted(std::string what) : what_(std::move(what)) {}
  const char* what() const noexcept { return what_.c_str(); }
  int code() const { return kInterruptedExitCode; }

 private:
  std::string what_;
};

// Installs the handler for SIGINT and SIGTERM (idempotent).
void install_interrupt_handlers();

// True once SIGINT or SIGTERM arrived (or request_interrupt was called). Cheap: one relaxed atomic load.
bool interrupt_requested();

// The signal that was received (SIGINT, SIGTERM), 0 when none.
int interrupt_signal();

// Throws Interrupted naming the signal and `where` ("the strategy dialogue", "obligation riccati") when an
// interruption was requested; otherwise returns.
void check_interrupted(std::string_view where);

// Time budgets (issue 15): the same safe points also stop work past a deadline, by throwing BudgetExhausted,
// which, like Interrupted, is outside the std::exception hierarchy so that no handler of ordinary errors turns
// it into a refutation or a failed sample; whoever set the budget catches it and reports the work inconclusive.
// While the deadline is past, interrupt_requested() is true too (so CVODE callbacks and parallel workers stop).
class BudgetExhausted {
 public:
  explicit BudgetExhausted(std::string what) : what_(std::move(what)) {}
  const char* what() const noexcept { return what_.c_str(); }

 private:
  std::string what_;
};

// Sets the calling thread's deadline to min(the current one, now + seconds) for the scope's lifetime and restores
// the previous one on destruction (scopes nest: an obligation's budget inside the synthesis budget). seconds <= 0
// or infinite: no new limit. Deadlines are per thread: concurrent syntheses (mcverify bench --jobs) never see each
// other's budgets, and worker threads run under their parent's through InheritedDeadline.
class ScopedDeadline {
 public:
  explicit ScopedDeadline(double seconds);
  ~ScopedDeadline();
  ScopedDeadline(const ScopedDeadline&) = delete;
  ScopedDeadline& operator=(const ScopedDeadline&) = delete;
  // True when this scope's own deadline has passed (and not only an enclosing one).
  bool expired() const;
  double seconds() const { return seconds_; }

 private:
  long long previous_ = 0, mine_ = 0;  // steady-clock nanoseconds; 0: none
  double seconds_ = 0.0;
};

// True when the calling thread's deadline is set and has passed.
bool deadline_passed();

// The calling thread's deadline (opaque; 0: none), for the threads it starts: each runs its work under
// `const InheritedDeadline scope(parent_deadline);` so that the parent's budget bounds it too.
long long current_deadline();
class InheritedDeadline {
 public:
  explicit InheritedDeadline(long long deadline);
  ~InheritedDeadline();
  InheritedDeadline(const InheritedDeadline&) = delete;
  InheritedDeadline& operator=(const InheritedDeadline&) = delete;

 private:
  long long previous_;
};

// As if `signal` had arrived, and the reset: for tests of the safe points.
void request_interrupt(int signal);
void clear_interrupt();

}  // namespace mcv
