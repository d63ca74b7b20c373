#!/usr/bin/env bash
# Installs every Debian package mcverify needs to build, test and benchmark.
# Idempotent: when everything is present it only checks (dpkg-query) and exits quickly.
# The package list lives here and nowhere else.
set -euo pipefail

PACKAGES=(
  # toolchain (clang and its runtime libraries: libFuzzer and the sanitizers, for make fuzz)
  g++ cmake make pkg-config clang libclang-rt-14-dev
  # numerics and robotics
  libeigen3-dev libsimbody-dev coinor-libipopt-dev libcgal-dev libfcl-dev
  libsundials-dev libsuitesparse-dev liblapacke-dev libslicot-dev
  # I/O, CLI, networking, hashing
  nlohmann-json3-dev libyaml-cpp-dev libcli11-dev libfmt-dev liburdfdom-dev
  libcurl4-openssl-dev libssl-dev libcpp-httplib-dev
  # tests and benchmarks
  libgtest-dev libgmock-dev libbenchmark-dev
  # MPI ranks of `mcverify bench` (mpirun comes with openmpi-bin)
  libopenmpi-dev openmpi-bin
  # reference solvers for benchmarks only (never linked into the product)
  python3-scipy octave octave-control
)

# One dpkg-query for all packages; those it does not report as installed are missing.
installed=$(dpkg-query -W -f='${Package} ${Status}\n' "${PACKAGES[@]}" 2>/dev/null |
            awk '$NF == "installed" {sub(/:.*/, "", $1); print $1}' || true)
missing=()
for p in "${PACKAGES[@]}"; do
  grep -qx -- "$p" <<<"$installed" || missing+=("$p")
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#PACKAGES[@]} packages present"
  exit 0
fi

echo "install-deps: installing ${#missing[@]} missing package(s): ${missing[*]}"
if [ "$(id -u)" -ne 0 ]; then
  if command -v sudo >/dev/null 2>&1; then SUDO=sudo; else
    echo "install-deps: error: not root and no sudo; run as root: apt-get install -y ${missing[*]}" >&2
    exit 1
  fi
else
  SUDO=
fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
echo "install-deps: done"
