#!/usr/bin/env bash
# `make sanitize`: the test suite under sanitizers, each in its own build folder (JOBS, default 2).
#   scripts/sanitize.sh asan   every test (ctest) built with -fsanitize=address,undefined    (ASAN_BUILD=build-asan)
#   scripts/sanitize.sh tsan   the multithreaded tests built with -fsanitize=thread          (TSAN_BUILD=build-tsan)
#   scripts/sanitize.sh ci     the part that fits in CI (benchmarks/RESULTS.md "Sanitizers"): ASan+UBSan on the
#                              unit tests of core, lang and verify (ASAN_TARGETS), then tsan
# Extra CMake flags (e.g. the ccache launcher) in SANITIZE_CMAKE_FLAGS. Any report fails the run.
set -euo pipefail
cd "$(dirname "$0")/.."
jobs=${JOBS:-2}
flags=${SANITIZE_CMAKE_FLAGS:-}

# Runs test executables of a build directly (from the source root, as ctest does: WORKING_DIRECTORY).
run_tests() {
  local build=$1 t exe
  shift
  for t in "$@"; do
    exe=$(find "$build/tests" -type f -name "$t" | head -1)
    [ -n "$exe" ] || { echo "sanitize: no test executable $t in $build" >&2; exit 1; }
    echo "sanitize: $t"
    "$exe" --gtest_brief=1
  done
}

set_asan_options() {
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
}

configure() {  # build folder, sanitizers
  # shellcheck disable=SC2086
  cmake -S . -B "$1" -DCMAKE_BUILD_TYPE=Release -DMCVERIFY_SANITIZE="$2" $flags >/dev/null
}

tsan() {
    build=${TSAN_BUILD:-build-tsan}
    # The tests that run work on several threads (verify/ensemble.h thread pools, concurrent evaluation of
    # expressions).
    tests=(${TSAN_TESTS:-verify_ensemble_test verify_invariance_spec_test verify_obligations_test lang_expression_test})
    configure "$build" thread
    cmake --build "$build" -j "$jobs" --target "${tests[@]}"
    export TSAN_OPTIONS=${TSAN_OPTIONS:-halt_on_error=1:second_deadlock_stack=1}
    run_tests "$build" "${tests[@]}"
}

case "${1:?usage: scripts/sanitize.sh asan|tsan|ci}" in
  asan)
    build=${ASAN_BUILD:-build-asan}
    configure "$build" address,undefined
    cmake --build "$build" -j "$jobs"
    set_asan_options
    (cd "$build" && ctest --output-on-failure -j "$jobs" --timeout 1800 ${ASAN_TESTS:+-R "$ASAN_TESTS"})
    ;;
  tsan) tsan ;;
  ci)
    build=${ASAN_BUILD:-build-asan}
    targets=(${ASAN_TARGETS:-core_test core_fuzz_regression_test lang_lang_test lang_expression_test lang_interval_test
             lang_fuzz_test verify_certificate_test verify_invariance_spec_test verify_sampling_test
             verify_level_set_cover_test verify_fuzz_regression_test})
    configure "$build" address,undefined
    cmake --build "$build" -j "$jobs" --target "${targets[@]}"
    set_asan_options
    run_tests "$build" "${targets[@]}"
    tsan
    ;;
  *) echo "scripts/sanitize.sh: expected asan, tsan or ci, found \"$1\"" >&2; exit 2 ;;
esac
