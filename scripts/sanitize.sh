#!/usr/bin/env bash
# `make sanitize`: the test suite under sanitizers, each in its own build folder (JOBS, default 2).
#   scripts/sanitize.sh asan   every test (ctest) built with -fsanitize=address,undefined    (ASAN_BUILD=build-asan)
#   scripts/sanitize.sh tsan   the multithreaded tests built with -fsanitize=thread          (TSAN_BUILD=build-tsan)
# Extra CMake flags (e.g. the ccache launcher) in SANITIZE_CMAKE_FLAGS. Any report fails the run.
set -euo pipefail
cd "$(dirname "$0")/.."
jobs=${JOBS:-2}
flags=${SANITIZE_CMAKE_FLAGS:-}

case "${1:?usage: scripts/sanitize.sh asan|tsan}" in
  asan)
    build=${ASAN_BUILD:-build-asan}
    # shellcheck disable=SC2086
    cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=Release -DMCVERIFY_SANITIZE=address,undefined $flags >/dev/null
    cmake --build "$build" -j "$jobs"
    # Simbody, SUNDIALS, Ipopt, LAPACK and the other Debian libraries are not instrumented:
    #  - container-overflow: libstdc++ (g++ 12) annotates no containers unless _GLIBCXX_SANITIZE_VECTOR is
    #    defined, so instrumented and uninstrumented code cannot disagree about a vector's bounds: left on;
    #  - detect_odr_violation: our libraries are static and linked once per executable, the Debian ones are not
    #    instrumented (ASan registers no globals of theirs), so a report would be our own ODR bug: left on;
    #  - leaks: on; scripts/lsan.supp lists leaks inside Debian libraries (none of ours);
    #  - UBSan aborts on the first report (-fno-sanitize-recover=undefined), halt_on_error for the runtime too.
    asan=detect_leaks=1:detect_odr_violation=2:strict_string_checks=1:check_initialization_order=1:abort_on_error=1
    export ASAN_OPTIONS=${ASAN_OPTIONS:-$asan}
    export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
    export LSAN_OPTIONS=${LSAN_OPTIONS:-suppressions=$PWD/scripts/lsan.supp:print_suppressions=0}
    (cd "$build" && ctest --output-on-failure -j "$jobs" --timeout 1800 ${ASAN_TESTS:+-R "$ASAN_TESTS"})
    ;;
  tsan)
    build=${TSAN_BUILD:-build-tsan}
    # The tests that run work on several threads (verify/ensemble.h thread pools, concurrent evaluation of
    # expressions).
    tests=(${TSAN_TESTS:-verify_ensemble_test verify_invariance_spec_test verify_obligations_test lang_expression_test})
    # shellcheck disable=SC2086
    cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=Release -DMCVERIFY_SANITIZE=thread $flags >/dev/null
    cmake --build "$build" -j "$jobs" --target "${tests[@]}"
    export TSAN_OPTIONS=${TSAN_OPTIONS:-halt_on_error=1:second_deadlock_stack=1}
    for t in "${tests[@]}"; do
      exe=$(find "$build/tests" -type f -name "$t" | head -1)
      echo "tsan: $t"
      "$exe" --gtest_brief=1   # from the source root, as ctest runs them (WORKING_DIRECTORY)
    done
    ;;
  *) echo "scripts/sanitize.sh: expected asan or tsan, found \"$1\"" >&2; exit 2 ;;
esac
