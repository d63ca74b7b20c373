#!/usr/bin/env bash
# The main job end to end, timed: `mcverify synthesize --task tasks/balance.yaml --certify` with the builtin
# designer (what `make demo` runs after the build), three times, with wall and CPU time and each obligation's
# seconds from the certificate. The "Synthesis" section of benchmarks/RESULTS.md quotes this output.
# Usage: benchmarks/synth/run.sh [BUILD_DIR] [repeats]
set -euo pipefail
BUILD=${1:-build}
REPEATS=${2:-3}
cd "$(dirname "$0")/../.."
cmake --build "$BUILD" --target mcverify -j2 >/dev/null
OUT=$(mktemp -d)
trap 'rm -rf "$OUT"' EXIT
echo "load: $(cut -d' ' -f1-3 /proc/loadavg)"
for i in $(seq 1 "$REPEATS"); do
  /usr/bin/time -f "run $i: %e s wall, %U s user, %S s system, %M kB max RSS" \
    "$BUILD/bin/mcverify" synthesize --task tasks/balance.yaml --certify --out "$OUT/run$i" >/dev/null
done
python3 - "$OUT/run1/certificate.json" <<'PY'
import json, sys
c = json.load(open(sys.argv[1]))
print("| obligation | status | samples | seconds |\n|---|---|---|---|")
for o in c["obligations"]:
    st = o["evidence"].get("statistics", {})
    print(f"| {o['name']} | {o['status']} | {st.get('samples', '-')} | {o['seconds']:.3f} |")
PY
echo "load: $(cut -d' ' -f1-3 /proc/loadavg)"
