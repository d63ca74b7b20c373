#!/usr/bin/env bash
# `make bench`: runs every benchmark that exists, in one go. Each benchmarks/<area>/run.sh prints its table;
# the figures recorded in benchmarks/RESULTS.md were produced by these scripts (the command is quoted there).
set -euo pipefail
BUILD=${1:-build}
cd "$(dirname "$0")/.."
status=0
for script in benchmarks/*/run.sh; do
  [ -e "$script" ] || continue
  echo "== $script"
  bash "$script" "$BUILD" || status=$?
done
exit $status
