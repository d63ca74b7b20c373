"""Accuracy on the CAREX / DAREX benchmark collections (Benner, Laub, Mehrmann 1995; SLICOT BB01AD / BB02AD):
mcverify vs SciPy's solve_continuous_are / solve_discrete_are, both scored by the same relative residual
(common.residual_rel) and, where the collection gives the exact X, the relative error. The examples and their
parameters match tests/verify/riccati_benchmark_collections_test.cc. Prints a Markdown table.

Usage: /usr/bin/python3 benchmarks/riccati/accuracy.py BUILD_DIR WORK_DIR"""

import os
import sys

import numpy as np

import common

I = np.eye
O = np.ones


def carex():
    ex = []
    ex.append(("CAREX 1", "care", np.array([[0, 1], [0, 0.]]), np.array([[0], [1.]]), np.diag([1, 2.]), I(1), None,
               np.array([[2, 1], [1, 2.]])))
    Q = np.array([[9, 6], [6, 4.]])
    ex.append(("CAREX 2", "care", np.array([[4, 3], [-4.5, -3.5]]), np.array([[1], [-1.]]), Q, I(1), None,
               (1 + np.sqrt(2)) * Q))
    ex.append(("CAREX 3", "care",
               np.array([[0, 1, 0, 0], [0, -1.89, 0.39, -5.53], [0, -0.034, -2.98, 2.43], [0.034, -0.0011, -0.99, -0.21]]),
               np.array([[0, 0], [0.36, -1.6], [-0.95, -0.032], [0.03, 0]]),
               np.array([[2.313, 2.727, 0.688, 0.023], [2.727, 4.271, 1.148, 0.323], [0.688, 1.148, 0.313, 0.102],
                         [0.023, 0.323, 0.102, 0.083]]), I(2), None, None))
    A = np.diag([-0.991, -1.051, -1.118, -1.548, -1.640, -1.721, -1.823, -1.943])
    A += np.diag([0.529, 0.596, 0.596, 0.718, 0.799, 0.901, 1.021], 1)
    A += np.diag([0.522, 0.522, 0.522, 0.922, 0.922, 0.922, 0.922], -1)
    B = 0.001 * np.array([[3.84, 4.00, 37.60, 3.08, 2.36, 2.88, 3.08, 3.00],
                          [-2.88, -3.04, -2.80, -2.32, -3.32, -3.82, -4.12, -3.96]]).T
    Q12 = np.array([[0.5, 0, 0, 0.1], [0.1, 0, 0, 0], [0, 0.5, 0, 0], [0, 0, 0, 0]])
    ex.append(("CAREX 4", "care", A, B, np.block([[I(4), Q12], [Q12.T, 0.1 * I(4)]]), I(2), None, None))
    A = np.array([[-4.019, 5.12, 0, 0, -2.082, 0, 0, 0, 0.87], [-0.346, 0.986, 0, 0, -2.34, 0, 0, 0, 0.97],
                  [-7.909, 15.407, -4.069, 0, -6.45, 0, 0, 0, 2.68], [-21.816, 35.606, -0.339, -3.87, -17.8, 0, 0, 0, 7.39],
                  [-60.196, 98.188, -7.907, 0.34, -53.008, 0, 0, 0, 20.4], [0, 0, 0, 0, 94.0, -147.2, 0, 53.2, 0],
                  [0, 0, 0, 0, 0, 94.0, -147.2, 0, 0], [0, 0, 0, 0, 0, 12.8, 0, -31.6, 0],
                  [0, 0, 0, 0, 12.8, 0, 0, 18.8, -31.6]])
    B = np.array([[0.010, 0.003, 0.009, 0.024, 0.068, 0, 0, 0, 0], [-0.011, -0.021, -0.059, -0.162, -0.445, 0, 0, 0, 0],
                  [-0.151, 0, 0, 0, 0, 0, 0, 0, 0]]).T
    ex.append(("CAREX 5", "care", A, B, I(9), I(3), None, None))
    d = 1e-6; dd = d * d; s = np.sqrt(1 + dd); s2 = 2 + s
    ex.append(("CAREX 7 (eps 1e-6)", "care", np.array([[1, 0], [0, -2.]]), np.array([[d], [0]]), O((2, 2)), I(1), None,
               np.array([[(1 + s) / dd, 1 / s2], [1 / s2, (1 - dd / s2 ** 2) / 4]])))
    d = 1e-8
    ex.append(("CAREX 8 (eps 1e-8)", "care", np.array([[-0.1, 0], [0, -0.02]]), np.array([[0.1, 0], [0.001, 0.01]]),
               np.array([[100, 1000], [1000, 10000.]]), np.array([[1 + d, 1], [1, 1.]]), None, None))
    d = 1e6; s = np.sqrt(1 + 2 * d)
    ex.append(("CAREX 9 (eps 1e6)", "care", np.array([[0, d], [0, 0]]), np.array([[0], [1.]]), I(2), I(1), None,
               np.array([[s / d, 1], [1, s]])))
    d = 1e-7; d1 = d + 1
    x1 = (2 * d1 + np.sqrt(2 * d1 ** 2 + 2) + np.sqrt(2) * d) / 2; x2 = x1 / (x1 - d1)
    ex.append(("CAREX 10 (eps 1e-7)", "care", np.array([[d1, 1], [1, d1]]), I(2), d * d * I(2), I(2), None,
               np.array([[x1, x2], [x2, x1]])))
    d = 1e-6
    ex.append(("CAREX 11 (eps 1e-6)", "care", np.array([[3 - d, 1], [4, 2 - d]]), O((2, 1)),
               np.array([[4 * d - 11, 2 * d - 5], [2 * d - 5, 2 * d - 2]]), I(1), None, np.array([[2, 1], [1, 1.]])))
    d = 1e6; dd = d * d
    C = I(3) - 2 / 3 * O((3, 3))
    Q = C @ np.diag([1 / d, 1, d]) @ C
    x = np.array([dd + np.sqrt(1 + dd * dd), 2 * dd + np.sqrt(d + 4 * dd * dd), 3 * dd + d * np.sqrt(1 + 9 * dd)])
    ex.append(("CAREX 12 (eps 1e6)", "care", d * (C @ np.diag([1., 2, 3]) @ C), I(3), (Q + Q.T) / 2, d * I(3), None,
               C @ np.diag(x) @ C))
    d = 1e-6
    ex.append(("CAREX 13 (eps 1e-6)", "care",
               np.array([[0, 0.4, 0, 0], [0, 0, 0.345, 0], [0, -0.524 / d, -0.465 / d, 0.262 / d], [0, 0, 0, -1 / d]]),
               np.array([[0], [0], [0], [1 / d]]), np.diag([1., 0, 1, 0]), I(1), None, None))
    for d in (1e-3, 1e-6):
        ex.append((f"CAREX 14 (eps {d:g})", "care", np.array([[-d, 1, 0, 0], [-1, -d, 0, 0], [0, 0, d, 1], [0, 0, -1, d]]),
                   O((4, 1)), O((4, 4)), I(1), None, None))
    l = 20; n = 2 * l - 1
    A = np.zeros((n, n)); B = np.zeros((n, l)); C = np.zeros((l - 1, n))
    for i in range(1, l):
        j = 2 * i; k = j - 1
        A[k - 1, k - 1] = -1; A[j - 1, k - 1] = 1; A[j - 1, j] = -1; B[k - 1, i - 1] = 1; C[i - 1, j - 1] = 1
    A[n - 1, n - 1] = -1; B[n - 1, l - 1] = 1
    ex.append(("CAREX 15 (l 20)", "care", A, B, 10 * C.T @ C, I(l), None, None))
    n = 64
    A = np.diag(O(n - 1), -1) + np.diag(-2 * O(n)) + np.diag(O(n - 1), 1); A[n - 1, 0] = 1; A[0, n - 1] = 1
    cv = np.cos(2 * np.pi * np.arange(n) / n)
    su = -2 + 2 * cv + np.sqrt(5 - 8 * cv + 4 * cv ** 2)
    c = np.real(np.fft.fft(su) / n)
    X = np.array([[c[abs(i - j)] for j in range(n)] for i in range(n)])
    ex.append(("CAREX 16 (n 64)", "care", A, I(n), I(n), I(n), None, X))
    n = 21
    A = np.diag(O(n - 1), 1); B = np.zeros((n, 1)); B[n - 1, 0] = 1; Q = np.zeros((n, n)); Q[0, 0] = 1
    ex.append(("CAREX 17 (n 21)", "care", A, B, Q, I(1), None, None))
    l = 30; n = 2 * l; mu, kappa, delta = 4.0, 1.0, 4.0
    T = np.diag(np.r_[1, 2 * O(l - 2), 1]) - np.diag(O(l - 1), 1) - np.diag(O(l - 1), -1)
    A = np.block([[np.zeros((l, l)), I(l)], [-kappa / mu * T, -delta / mu * I(l)]])
    B = np.zeros((n, 2)); B[l, 0] = 1 / mu; B[n - 1, 1] = -1 / mu
    ex.append(("CAREX 19 (l 30)", "care", A, B, I(n), I(2), None, None))
    return ex


def darex():
    ex = []
    Q = np.array([[9, 6], [6, 4.]])
    ex.append(("DAREX 1", "dare", np.array([[4, 3], [-4.5, -3.5]]), np.array([[1], [-1.]]), Q, I(1), None,
               (1 + np.sqrt(5)) / 2 * Q))
    ex.append(("DAREX 2", "dare", np.array([[0.9512, 0], [0, 0.9048]]), np.array([[4.877, 4.877], [-1.1895, 3.569]]),
               np.diag([0.005, 0.02]), np.diag([1 / 3, 3]), None, None))
    ex.append(("DAREX 3 (R = 0)", "dare", np.array([[2, -1], [1, 0.]]), np.array([[1], [0.]]), np.diag([0, 1.]),
               np.zeros((1, 1)), None, I(2)))
    d = -4 / 11
    ex.append(("DAREX 4 (R singular, S)", "dare", np.array([[0, 1], [0, -1.]]), np.array([[1, 0], [2, 1.]]),
               np.array([[d, d], [d, 7 / 11]]), np.array([[9, 3], [3, 1.]]), np.array([[3, 1], [-1, 7.]]), None))
    ex.append(("DAREX 5", "dare", np.array([[0, 1], [0, 0.]]), np.array([[0], [1.]]), np.array([[1, 2], [2, 4.]]), I(1),
               None, np.array([[1, 2], [2, 2 + np.sqrt(5)]])))
    A = 0.998 * I(4); A[0, 1] = 0.067; A[1, 0] = -0.067; A[2, 3] = 0.153; A[3, 2] = -0.153
    ex.append(("DAREX 6", "dare", A, np.array([[0.0033, 0.02], [0.1, -0.0007], [0.04, 0.0073], [-0.0028, 0.1]]),
               np.array([[1.87, 0, 0, -0.244], [0, 0.744, 0.205, 0], [0, 0.205, 0.589, 0], [-0.244, 0, 0, 1.048]]),
               I(2), None, None))
    ex.append(("DAREX 7", "dare",
               np.array([[0.98475, -0.079903, 0.0009054, -0.0010765], [0.041588, 0.99899, -0.035855, 0.012684],
                         [-0.54662, 0.044916, -0.32991, 0.19318], [2.6624, -0.10045, -0.92455, -0.26325]]),
               np.array([[0.0037112, 0.0007361], [-0.087051, 9.3411e-6], [-1.19844, -4.1378e-4], [-3.1927, 9.2535e-4]]),
               0.01 * I(4), I(2), None, None))
    B = -np.triu(O((4, 4))) + 2 * I(4)
    C = np.triu(O((4, 4))) + np.diag(O(2), 2); C[3, 3] += 3
    Q0 = np.array([[2, -1, 0, 0], [-1, 2, -1, 0], [0, -1, 2, 0], [0, 0, 0, 0.]])
    A = B @ np.array([[0.4, 0, 0, 0], [1, 0.6, 0, 0], [0, 1, 0.8, 0], [0, 0, 0, -0.999982]]) @ C
    ex.append(("DAREX 8 (eigenvalue -0.999982)", "dare", A, B, C.T @ Q0 @ C, I(4), None, None))
    A = 0.01 * np.array([[95.407, 1.9643, 0.3597, 0.0673, 0.019], [40.849, 41.317, 16.084, 4.4679, 1.1971],
                         [12.217, 26.326, 36.149, 15.93, 12.383], [4.1118, 12.858, 27.209, 21.442, 40.976],
                         [0.1305, 0.5808, 1.875, 3.6162, 94.28]])
    B = 0.01 * np.array([[0.0434, 2.6606, 3.753, 3.6076, 0.4617], [-0.0122, -1.0453, -5.51, -6.6, -0.9148]]).T
    ex.append(("DAREX 9", "dare", A, B, I(5), I(2), None, None))
    A = np.kron(I(2), np.diag([1., 1], 1))
    B = np.array([[0, 0, 1, 0, 0, 0], [0, 0, 0, 0, 0, 1.]]).T
    C = np.array([[1, 1, 0, 0, 0, 0], [0, 0, 0, 1, -1, 0.]]); D = np.array([[1, 0], [1, 0.]])
    ex.append(("DAREX 10 (S)", "dare", A, B, C.T @ C, I(2) + D.T @ D, C.T @ D, None))
    d = 1e6
    ex.append(("DAREX 12 (eps 1e6)", "dare", np.array([[0, d], [0, 0]]), np.array([[0], [1.]]), I(2), I(1), None,
               np.diag([1, 1 + d * d])))
    U = I(3) - 2 / 3 * O((3, 3))
    ex.append(("DAREX 13 (eps 1e6)", "dare", U @ np.diag([0., 1, 3]) @ U, I(3), d * I(3), d * I(3), None,
               d * U @ np.diag([1, (1 + np.sqrt(5)) / 2, (9 + np.sqrt(85)) / 2]) @ U))
    tau, Dd, K, r = 1e8, 1.0, 1.0, 0.25
    alpha = 1 - Dd / tau; beta = K * Dd / tau
    A = np.diag(O(3), -1); A[0, 0] = alpha
    B = np.array([[beta], [0], [0], [0]]); Q = np.diag([0, 0, 0, 1.])
    dd0 = (alpha + 1) * (alpha - 1); dd = (r * tau / K / Dd) * tau / K / Dd
    X = I(4); X[0, 0] = dd * dd0 / 2 + 0.5 + np.sqrt(0.25 * (dd * dd0 + 1) ** 2 + dd)
    ex.append(("DAREX 14 (tau 1e8)", "dare", A, B, Q, np.array([[r]]), None, X))
    n = 100
    A = np.diag(O(n - 1), 1); B = np.zeros((n, 1)); B[n - 1, 0] = 1
    ex.append(("DAREX 15 (n 100)", "dare", A, B, I(n), I(1), None, np.diag(np.arange(1, n + 1.))))
    return ex


def rel_err(X, Xe):
    if Xe is None or X is None:
        return float("nan")
    return np.linalg.norm(X - Xe) / np.linalg.norm(Xe)


def main():
    build, work = sys.argv[1], sys.argv[2]
    binary = os.path.join(build, "bin", "mcverify")
    os.makedirs(work, exist_ok=True)
    print("| example | mcverify status | res mcverify | res SciPy | err mcverify | err SciPy |")
    print("|---|---|---:|---:|---:|---:|")
    for name, kind, A, B, Q, R, S, Xe in carex() + darex():
        path = os.path.join(work, name.replace(" ", "_").replace("(", "").replace(")", "").replace(",", "") + ".json")
        common.write_case(path, kind, A, B, Q, R, S, description=name)
        _, M = common.read_case(path)
        _, X_mc, st = common.run_mcverify(binary, path, path + ".out", 1)
        _, X_sp, st_sp = common.run_scipy(kind, M, 1)
        r_mc, r_sp = common.residual_rel(kind, M, X_mc), common.residual_rel(kind, M, X_sp)
        sp_note = "" if st_sp == "solved" else " (SciPy: error)"
        print(f"| {name}{sp_note} | {st} | {common.fmt_res(r_mc)} | {common.fmt_res(r_sp)} | "
              f"{common.fmt_res(rel_err(X_mc, Xe))} | {common.fmt_res(rel_err(X_sp, Xe))} |", flush=True)


if __name__ == "__main__":
    main()
