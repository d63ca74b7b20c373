#include "core/interrupt.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>

namespace mcv {

namespace {

// Lock-free on every platform we build for, hence usable from a signal handler.
std::atomic<int> g_signal{0};
static_assert(std::atomic<int>::is_always_lock_free, "the interrupt flag must be lock-free");

extern "C" void on_interrupt(int sig) {
  int none = 0;
  if (!g_signal.compare_exchange_strong(none, sig)) {
    // Second signal: the user insists; the default action ends the process now.
    std::signal(sig, SIG_DFL);
    std::raise(sig);
  }
}

// The calling thread's deadline in steady-clock nanoseconds since its epoch; 0: none. Thread-local, so that
// concurrent syntheses (mcverify bench --jobs) each run under their own budgets; worker threads inherit their
// parent's (InheritedDeadline, verify/ensemble.cpp's parallel_for).
thread_local long long t_deadline = 0;

long long now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

const char* signal_name(int sig) {
  switch (sig) {
    case SIGINT: return "SIGINT";
    case SIGTERM: return "SIGTERM";
    default: return "a signal";
  }
}

}  // namespace

void install_interrupt_handlers() {
  struct sigaction sa {};
  sa.sa_handler = on_interrupt;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = SA_RESTART;  // blocking calls resume; the flag is polled at the next safe point
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

bool deadline_passed() {
  const long long d = t_deadline;
  return d != 0 && now_ns() >= d;
}

long long current_deadline() { return t_deadline; }

InheritedDeadline::InheritedDeadline(long long deadline) : previous_(t_deadline) { t_deadline = deadline; }

InheritedDeadline::~InheritedDeadline() { t_deadline = previous_; }

bool interrupt_requested() { return g_signal.load(std::memory_order_relaxed) != 0 || deadline_passed(); }

int interrupt_signal() { return g_signal.load(std::memory_order_relaxed); }

void check_interrupted(std::string_view where) {
  const int sig = interrupt_signal();
  if (sig != 0) throw Interrupted(std::string("interrupted by ") + signal_name(sig) + " during " + std::string(where));
  if (deadline_passed()) throw BudgetExhausted("the time budget ran out during " + std::string(where));
}

ScopedDeadline::ScopedDeadline(double seconds) : previous_(t_deadline), mine_(previous_), seconds_(seconds) {
  if (!(seconds > 0.0) || !std::isfinite(seconds)) return;
  const long long candidate = now_ns() + static_cast<long long>(std::min(seconds, 1e9) * 1e9);
  mine_ = previous_ == 0 ? candidate : std::min(previous_, candidate);
  t_deadline = mine_;
}

ScopedDeadline::~ScopedDeadline() { t_deadline = previous_; }

bool ScopedDeadline::expired() const { return mine_ != 0 && mine_ != previous_ && now_ns() >= mine_; }

void request_interrupt(int signal) { g_signal.store(signal); }

void clear_interrupt() { g_signal.store(0); }

}  // namespace mcv
