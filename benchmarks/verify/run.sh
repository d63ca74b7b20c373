#!/usr/bin/env bash
# Certification throughput: 4-state nonlinear closed loop (LQR cart-pole), T = 10 s, CVODE ensemble with 1 and
# 2 threads against fixed-step RK4 at the same endpoint accuracy; then sampling a safe set of 1e-6 of its region
# through an interval cover against plain rejection. Usage: benchmarks/verify/run.sh [BUILD_DIR]
set -euo pipefail
BUILD=${1:-build}
cd "$(dirname "$0")/../.."
cmake --build "$BUILD" --target bench_verify_throughput bench_level_set_sampling -j2 >/dev/null
"$BUILD/bin/bench_verify_throughput" "${@:2}"
"$BUILD/bin/bench_level_set_sampling"
