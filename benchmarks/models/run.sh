#!/usr/bin/env bash
# Plant micro-benchmark; the "Plant" section of benchmarks/RESULTS.md quotes this command's output.
set -euo pipefail
BUILD=${1:-build}
cd "$(dirname "$0")/../.."
cmake --build "$BUILD" --target bench_plant -j2 >/dev/null
taskset -c 0 "$BUILD/bin/bench_plant" --benchmark_min_time=0.5 2>/dev/null || "$BUILD/bin/bench_plant" --benchmark_min_time=0.5
