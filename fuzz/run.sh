#!/usr/bin/env bash
# Runs every libFuzzer target of a fuzz build for a bounded number of executions (`make fuzz`).
#   fuzz/run.sh BUILD_DIR [RUNS] [TARGET...]      (RUNS default 100000; FUZZ_TIMEOUT: seconds per input, 10)
# Seeds: the inputs of the tests (tests/*/data, tasks/, the extractor's answers) and fuzz/seeds/<target>/.
# The working corpus grows in BUILD_DIR/fuzz/corpus/<target>; a crash, hang (> FUZZ_TIMEOUT per input), leak or
# sanitizer report leaves the input in BUILD_DIR/fuzz/artifacts/ and fails the run. Per target it prints the
# executions, the seconds and the rate (libFuzzer's final statistics).
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:?usage: fuzz/run.sh BUILD_DIR [RUNS] [TARGET...]}
runs=${2:-100000}
shift $(( $# >= 2 ? 2 : 1 ))
targets=("$@")
[ ${#targets[@]} -gt 0 ] || targets=(fuzz_lang fuzz_expression fuzz_extract fuzz_invariance_spec fuzz_certificate
                                     fuzz_task_spec)
timeout_s=${FUZZ_TIMEOUT:-10}

# Seed folders and the longest input each target gets (bytes).
seeds_of() {
  case "$1" in
    fuzz_lang) echo "fuzz/seeds/lang tests/synth/data" ;;
    fuzz_expression) echo "fuzz/seeds/expression" ;;
    fuzz_extract) echo "tests/synth/data/answers" ;;
    fuzz_invariance_spec) echo "tests/verify/data tasks/examples" ;;
    fuzz_certificate) echo "fuzz/seeds/certificate" ;;
    fuzz_task_spec) echo "tasks tests/synth/data" ;;
  esac
}
max_len_of() {
  case "$1" in
    fuzz_certificate) echo 20000 ;;
    fuzz_expression) echo 1024 ;;
    *) echo 4096 ;;
  esac
}

# Leak detection on; Simbody and the other Debian libraries are not instrumented (see PITFALLS.md and
# benchmarks/RESULTS.md "Fuzzing"), nothing of theirs runs here.
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1:symbolize=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
mkdir -p "$build/fuzz/artifacts"
status=0
for t in "${targets[@]}"; do
  corpus="$build/fuzz/corpus/$t"
  mkdir -p "$corpus"
  seed_dirs=()
  for d in $(seeds_of "$t"); do
    # Only the files of the format (the data folders hold several kinds).
    case "$t" in
      fuzz_invariance_spec) pattern='*.spec.json' ;;
      fuzz_task_spec) pattern='*.yaml' ;;
      fuzz_lang) pattern='*.py' ;;
      *) pattern='*' ;;
    esac
    find "$d" -maxdepth 1 -type f -name "$pattern" -exec cp -t "$corpus" {} +
  done
  log="$build/fuzz/$t.log"
  start=$(date +%s)
  if "$build/fuzz/$t" -runs="$runs" -timeout="$timeout_s" -detect_leaks=1 -rss_limit_mb=2048 \
       -max_len="$(max_len_of "$t")" -print_final_stats=1 -artifact_prefix="$build/fuzz/artifacts/$t-" \
       "$corpus" >"$log" 2>&1; then
    result=ok
  else
    result=FAILED
    status=1
  fi
  secs=$(( $(date +%s) - start ))
  execs=$(awk '/stat::number_of_executed_units/ {print $2}' "$log")
  printf '%-22s %-6s executions %-10s %6d s  %s exec/s\n' "$t" "$result" "${execs:-?}" "$secs" \
         "$(awk '/stat::average_exec_per_sec/ {print $2}' "$log")"
  [ "$result" = ok ] || grep -E "ERROR|SUMMARY|Test unit written|deadly|timeout" "$log" | head -5
done
exit $status
