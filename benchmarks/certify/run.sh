#!/usr/bin/env bash
# Balance certification benchmark; the "Balance certification" section of benchmarks/RESULTS.md quotes this
# command's output. Usage: benchmarks/certify/run.sh [BUILD_DIR] [samples] [horizon_s]
set -euo pipefail
BUILD=${1:-build}
cd "$(dirname "$0")/../.."
cmake --build "$BUILD" --target bench_certify_balance -j2 >/dev/null
"$BUILD/bin/bench_certify_balance" "${@:2}"
