#!/usr/bin/env bash
# Executor benchmark; the "Executor" section of benchmarks/RESULTS.md quotes this command's output.
set -euo pipefail
BUILD=${1:-build}
cd "$(dirname "$0")/../.."
cmake --build "$BUILD" --target bench_exec -j2 >/dev/null
taskset -c 0 "$BUILD/bin/bench_exec" 2>/dev/null || "$BUILD/bin/bench_exec"
