#pragma once
// The benchmark's worker pool: body(i) for every i in [0, count) on `jobs` threads (the caller's among them).
// Interruption is checked before each item (`where` names the work); the first error stops the other threads
// from taking new items and is rethrown once they have finished theirs. Each item's work runs under its own
// time budgets (core/interrupt.h deadlines are per thread).

#include <cstddef>
#include <functional>

namespace mcv::bench {

void run_pool(std::size_t count, int jobs, const std::function<void(std::size_t)>& body, const char* where);

}  // namespace mcv::bench
