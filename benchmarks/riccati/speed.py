"""Riccati speed benchmark: mcverify vs SciPy vs Octave (control / SLICOT) on random stabilizable CARE and DARE
cases, n = 2 ... 256, m = max(1, n / 4), fixed seeds. Prints a Markdown table.

Usage: /usr/bin/python3 benchmarks/riccati/speed.py BUILD_DIR WORK_DIR"""

import os
import sys

import numpy as np

import common

SIZES = [2, 4, 8, 16, 32, 64, 128, 256]
SEED = 20240611


def repeats(n):
    return 200 if n <= 16 else 50 if n <= 32 else 20 if n <= 64 else 5 if n <= 128 else 3


def random_case(kind, n, m, rng):
    """Generic (A, B) are controllable; Q, R positive definite with condition numbers of order 10."""
    A = rng.standard_normal((n, n)) / np.sqrt(n)
    if kind == "dare":
        A *= 1.2  # spectral radius about 1.2: unstable modes to stabilize
    B = rng.standard_normal((n, m))
    L = rng.standard_normal((n, n)) / np.sqrt(n)
    Q = np.eye(n) + L @ L.T
    Mr = rng.standard_normal((m, m)) / np.sqrt(m)
    R = np.eye(m) + Mr @ Mr.T
    return A, B, Q, R


def main():
    build, work = sys.argv[1], sys.argv[2]
    binary = os.path.join(build, "bin", "mcverify")
    os.makedirs(work, exist_ok=True)
    cases = []
    for kind in ("care", "dare"):
        rng = np.random.default_rng(SEED if kind == "care" else SEED + 1)
        for n in SIZES:
            m = max(1, n // 4)
            path = os.path.join(work, f"{kind}_n{n}.json")
            common.write_case(path, kind, *random_case(kind, n, m, rng),
                              description=f"random stabilizable {kind}, n={n}, m={m}, seed {SEED}")
            cases.append((kind, n, m, path))
    octave = common.run_octave([(p, repeats(n)) for _, n, _, p in cases], work)
    print("| eq | n | m | mcverify | SciPy | Octave | SciPy / mcverify | Octave / mcverify "
          "| res mcverify | res SciPy | res Octave |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    for kind, n, m, path in cases:
        _, M = common.read_case(path)
        t_mc, X_mc, st_mc = common.run_mcverify(binary, path, path + ".out", repeats(n))
        t_sp, X_sp, _ = common.run_scipy(kind, M, repeats(n))
        t_oc, X_oc, _ = octave[path]
        r_mc, r_sp, r_oc = (common.residual_rel(kind, M, X) for X in (X_mc, X_sp, X_oc))
        flag = "" if st_mc == "solved" else f" ({st_mc})"
        print(f"| {kind.upper()} | {n} | {m} | {common.fmt_time(t_mc)}{flag} | {common.fmt_time(t_sp)} | "
              f"{common.fmt_time(t_oc)} | {t_sp / t_mc:.1f}x | {t_oc / t_mc:.1f}x | {common.fmt_res(r_mc)} | "
              f"{common.fmt_res(r_sp)} | {common.fmt_res(r_oc)} |", flush=True)


if __name__ == "__main__":
    main()
