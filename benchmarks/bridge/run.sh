#!/usr/bin/env bash
# Bridge benchmark; the "Robot bridge" section of benchmarks/RESULTS.md quotes this command's output.
#   benchmarks/bridge/run.sh [BUILD=build] [DURATION=60] [PRIORITY=10]
set -euo pipefail
BUILD=${1:-build}
cd "$(dirname "$0")/../.."
cmake --build "$BUILD" --target bridge_bench -j2 >/dev/null
"$BUILD/bin/bridge_bench" "${2:-60}" "${3:-10}"
