"""Shared pieces of the Riccati benchmarks: case files, the one residual formula every solver is scored by, and
the reference solvers (SciPy in this process, Octave in one batch process).

Run with Debian's /usr/bin/python3 (it sees python3-scipy)."""

import json
import os
import statistics
import subprocess
import time

import numpy as np
import scipy.linalg as sl


def write_case(path, kind, A, B, Q, R, S=None, description=None):
    case = {"kind": kind, "A": A.tolist(), "B": B.tolist(), "Q": Q.tolist(), "R": R.tolist()}
    if S is not None:
        case["S"] = S.tolist()
    if description:
        case["description"] = description
    with open(path, "w") as f:
        json.dump(case, f)


def read_case(path):
    with open(path) as f:
        c = json.load(f)
    mats = {k: np.array(c[k], dtype=float) for k in ("A", "B", "Q", "R")}
    n, m = mats["B"].shape
    mats["S"] = np.array(c["S"], dtype=float) if c.get("S") else np.zeros((n, m))
    return c["kind"], mats


def residual_rel(kind, M, X):
    """The common relative residual (the definition in verify/riccati.h), from X alone.

    CARE: ||A'X + XA - (XB+S) R^-1 (B'X+S') + Q||_F / (||Q|| + ||A'X + XA|| + ||(XB+S) R^-1 (B'X+S')||)
    DARE: ||A'XA - X - (A'XB+S)(R+B'XB)^-1(B'XA+S') + Q||_F / (||Q|| + ||A'XA|| + ||X|| + ||quad||)"""
    if X is None or not np.all(np.isfinite(X)):
        return float("nan")
    A, B, Q, R, S = M["A"], M["B"], M["Q"], M["R"], M["S"]
    nrm = np.linalg.norm
    if kind == "care":
        N = X @ B + S
        quad = N @ np.linalg.solve(R, N.T)
        lin = A.T @ X
        lin = lin + lin.T
        res = lin - quad + Q
        return nrm(res) / (nrm(Q) + nrm(lin) + nrm(quad))
    N = A.T @ X @ B + S
    quad = N @ np.linalg.solve(R + B.T @ X @ B, N.T)
    AXA = A.T @ X @ A
    res = AXA - X - quad + Q
    return nrm(res) / (nrm(Q) + nrm(AXA) + nrm(X) + nrm(quad))


def run_mcverify(binary, case_path, out_path, repeat):
    """Returns (median seconds of one in-process solve, X or None, status)."""
    proc = subprocess.run([binary, "riccati", "--input", case_path, "--output", out_path, "--repeat", str(repeat)],
                          capture_output=True, text=True)
    if proc.returncode == 2 or not os.path.exists(out_path):
        raise RuntimeError(f"mcverify failed on {case_path}: {proc.stderr}")
    with open(out_path) as f:
        r = json.load(f)
    X = np.array(r["X"], dtype=float) if r["X"] else None
    return r["seconds"], X, r["status"]


def run_scipy(kind, M, repeat):
    """Median seconds of one solve_*_are call (time.perf_counter around the call), X or None, status."""
    solve = sl.solve_continuous_are if kind == "care" else sl.solve_discrete_are
    S = M["S"] if np.any(M["S"]) else None
    times, X, status = [], None, "solved"
    for _ in range(repeat):
        t0 = time.perf_counter()
        try:
            X = solve(M["A"], M["B"], M["Q"], M["R"], s=S)
        except (np.linalg.LinAlgError, ValueError) as e:
            status, X = f"error: {e}", None
        times.append(time.perf_counter() - t0)
        if X is None:
            break
    return statistics.median(times), X, status


OCTAVE_SCRIPT = r"""
pkg load control
cases = jsondecode(fileread('@LIST@'));
fid = fopen('@OUT@', 'w');
fprintf(fid, '[');
for i = 1:numel(cases)
  c = cases(i);
  d = jsondecode(fileread(c.path));
  A = d.A; B = d.B; Q = d.Q; R = d.R;
  n = rows(A); m = columns(B);
  if isfield(d, 'S') && ~isempty(d.S), S = d.S; else S = zeros(n, m); end
  % jsondecode turns [[x]] into x and a column [[a],[b]] into a vector: restore the shapes.
  A = reshape(A, n, n); B = reshape(B, n, m); Q = reshape(Q, n, n); R = reshape(R, m, m); S = reshape(S, n, m);
  t = zeros(1, c.repeat); X = []; status = 'solved';
  for k = 1:c.repeat
    try
      tic;
      if strcmp(d.kind, 'care'), X = care(A, B, Q, R, S); else, X = dare(A, B, Q, R, S); end
      t(k) = toc;
    catch err
      t(k) = toc; X = []; status = ['error: ' err.message]; t = t(1:k); break;
    end
  end
  if i > 1, fprintf(fid, ','); end
  fprintf(fid, '{"path":%s,"seconds":%.17g,"status":%s,"X":%s}', jsonencode(c.path), median(t), ...
          jsonencode(status), jsonencode(X));
end
fprintf(fid, ']');
fclose(fid);
"""


def run_octave(jobs, workdir):
    """jobs: list of (case_path, repeat). One Octave process; timing with tic/toc inside Octave only.
    Returns {case_path: (seconds, X or None, status)}."""
    list_path = os.path.join(workdir, "octave_jobs.json")
    out_path = os.path.join(workdir, "octave_results.json")
    script_path = os.path.join(workdir, "octave_bench.m")
    with open(list_path, "w") as f:
        json.dump([{"path": p, "repeat": r} for p, r in jobs], f)
    with open(script_path, "w") as f:
        f.write(OCTAVE_SCRIPT.replace("@LIST@", list_path).replace("@OUT@", out_path))
    subprocess.run(["octave", "--no-gui", "--quiet", "--no-window-system", script_path], check=True,
                   capture_output=True, text=True)
    with open(out_path) as f:
        results = json.load(f)
    out = {}
    for r in results:
        X = np.array(r["X"], dtype=float) if r["X"] else None
        if X is not None and X.ndim == 0:
            X = X.reshape(1, 1)
        out[r["path"]] = (r["seconds"], X, r["status"])
    return out


def fmt_time(s):
    if s != s:
        return "n/a"
    if s < 1e-3:
        return f"{s * 1e6:.1f} us"
    if s < 1:
        return f"{s * 1e3:.2f} ms"
    return f"{s:.3f} s"


def fmt_res(r):
    return "n/a" if r != r else f"{r:.1e}"
