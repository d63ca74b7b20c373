#!/usr/bin/env bash
# Riccati benchmark: speed (mcverify vs SciPy vs Octave control/SLICOT, CARE and DARE, n = 2..256, m = max(1, n/4))
# and accuracy on the CAREX / DAREX collections (mcverify vs SciPy). Prints Markdown tables.
# Usage: benchmarks/riccati/run.sh [BUILD_DIR]   (default: build; needs BUILD_DIR/bin/mcverify)
# BLAS threads: OPENBLAS_NUM_THREADS defaults to 1 for all three solvers (the machine's cores are shared; set it
# to compare multi-threaded runs). Takes about a minute.
set -euo pipefail
HERE=$(cd "$(dirname "$0")" && pwd)
BUILD=${1:-build}
BIN="$BUILD/bin/mcverify"
[ -x "$BIN" ] || { echo "run.sh: $BIN not found: build the mcverify target first" >&2; exit 2; }
export OPENBLAS_NUM_THREADS=${OPENBLAS_NUM_THREADS:-1}
WORK=$(mktemp -d)
trap 'rm -rf "$WORK"' EXIT
PY=/usr/bin/python3  # Debian's interpreter: it sees python3-scipy
echo "## Riccati benchmark ($(date -u +%Y-%m-%d), $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs), OPENBLAS_NUM_THREADS=$OPENBLAS_NUM_THREADS)"
echo
echo "### Speed: median time of one solve, relative residual (common formula, computed in numpy for every solver)"
echo
"$PY" "$HERE/speed.py" "$BUILD" "$WORK/speed"
echo
echo "### Accuracy on CAREX / DAREX (relative residual by the same formula; error against the exact X where known)"
echo
"$PY" "$HERE/accuracy.py" "$BUILD" "$WORK/accuracy"
