#include "core/interrupt.h"

#include <atomic>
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

bool interrupt_requested() { return g_signal.load(std::memory_order_relaxed) != 0; }

int interrupt_signal() { return g_signal.load(std::memory_order_relaxed); }

void check_interrupted(std::string_view where) {
  const int sig = interrupt_signal();
  if (sig != 0) throw Interrupted(std::string("interrupted by ") + signal_name(sig) + " during " + std::string(where));
}

void request_interrupt(int signal) { g_signal.store(signal); }

void clear_interrupt() { g_signal.store(0); }

}  // namespace mcv
