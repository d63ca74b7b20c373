#!/usr/bin/env bash
# The main job, run by `make demo` after the build: the balance skill synthesized by the builtin (offline)
# designer, certified, and executed on the Simbody Gen3 + cart-pole plant. Reports land in reports/balance/.
set -euo pipefail
BUILD=${1:-build}
exec "$BUILD/bin/mcverify" synthesize --task tasks/balance.yaml --certify --designer builtin
