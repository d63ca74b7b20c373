#!/usr/bin/env bash
# The main job, run by `make demo` after the build.
set -euo pipefail
BUILD=${1:-build}
BIN="$BUILD/bin/mcverify"
if "$BIN" --help 2>/dev/null | grep -q ' synthesize'; then
  exec "$BIN" synthesize --task tasks/balance.yaml --certify
fi
# Until `synthesize` exists: the balance task's cart-pole LQR design and its eigenvalue check.
echo "demo: 'synthesize' is not built yet; running the cart-pole LQR design of the balance task (mcverify riccati)"
exec "$BIN" riccati --input tasks/examples/cartpole_care.json
