#!/usr/bin/env python3
"""Baseline for `hyperlpv synth`: the SAME change-of-variables LMIs (Scherer-Gahinet-Chilali,
docs/synthesis.md) with the same Chilali-Gahinet disk, written the way a Python (dkpy-style) user would,
with cvxpy + Clarabel. Run in the same session as the Rust synthesis and print both gammas and
both times.

    python benches/synth_baseline.py [--exe target/release/hyperlpv] [--config design.toml]

The generalized plant is read from the controller file the Rust run writes (its vertex
`generalized_plant` matrices, in the synthesis coordinates), so both solve the same data.
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile
import time

import numpy as np
import cvxpy as cp


def mat(rows):
    return np.array(rows, dtype=float).reshape(len(rows), -1) if rows else np.zeros((0, 0))


def cov_problem(vertices, disk, gamma_fixed=None, kappa=1e4):
    """gamma minimization (gamma_fixed None) or the back-off problem at gamma_fixed:
    maximize t s.t. the vertex LMIs of docs/synthesis.md §2, [X I; I Y] >= t I, X, Y <= kappa I, disk."""
    p0 = vertices[0]
    n = p0["A"].shape[0]
    nw, nz = p0["B1"].shape[1], p0["C1"].shape[0]
    nu, ny = p0["B2"].shape[1], p0["C2"].shape[0]
    X = cp.Variable((n, n), symmetric=True)
    Y = cp.Variable((n, n), symmetric=True)
    I = np.eye(n)
    if gamma_fixed is None:
        g = cp.Variable()
        cons = [cp.bmat([[X, I], [I, Y]]) >> 1e-8 * np.eye(2 * n)]
        objective = cp.Minimize(g)
    else:
        g = gamma_fixed
        t = cp.Variable()
        cons = [cp.bmat([[X - t * I, I], [I, Y - t * I]]) >> 0,
                X << kappa * I, Y << kappa * I]
        objective = cp.Maximize(t)
    for p in vertices:
        A, B1, B2, C1, C2 = p["A"], p["B1"], p["B2"], p["C1"], p["C2"]
        D11, D12, D21 = p["D11"], p["D12"], p["D21"]
        Ah = cp.Variable((n, n))
        Bh = cp.Variable((n, ny))
        Ch = cp.Variable((nu, n))
        Dh = cp.Variable((nu, ny))
        m11 = A @ Y + B2 @ Ch
        m21 = Ah + (A + B2 @ Dh @ C2).T
        m22 = X @ A + Bh @ C2
        m31 = (B1 + B2 @ Dh @ D21).T
        m32 = (X @ B1 + Bh @ D21).T
        m41 = C1 @ Y + D12 @ Ch
        m42 = C1 + D12 @ Dh @ C2
        m43 = D11 + D12 @ Dh @ D21
        F = cp.bmat([
            [m11 + m11.T, m21.T, m31.T, m41.T],
            [m21, m22 + m22.T, m32.T, m42.T],
            [m31, m32, -g * np.eye(nw), m43.T],
            [m41, m42, m43, -g * np.eye(nz)],
        ])
        k = 2 * n + nw + nz
        cons.append(0.5 * (F + F.T) << -1e-8 * np.eye(k))
        if disk is not None:
            s = 1.0 / disk
            top = cp.bmat([[-Y, -I], [-I, -X]])
            off = cp.bmat([[s * (A @ Y + B2 @ Ch), s * (A + B2 @ Dh @ C2)],
                           [s * Ah, s * (X @ A + Bh @ C2)]])
            G = cp.bmat([[top, off], [off.T, top]])
            cons.append(0.5 * (G + G.T) << -1e-8 * np.eye(4 * n))
    prob = cp.Problem(objective, cons)
    t0 = time.perf_counter()
    prob.solve(solver=cp.CLARABEL)
    total = time.perf_counter() - t0
    st = prob.solver_stats
    value = g.value if gamma_fixed is None else t.value
    return value, prob.status, total, st.solve_time, st.num_iters


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--exe", default="target/release/hyperlpv")
    ap.add_argument("--config", default=None)
    args = ap.parse_args()
    out = os.path.join(tempfile.mkdtemp(), "controller.json")
    cmd = [args.exe, "synth", "--out", out]
    if args.config:
        cmd += ["--config", args.config]
    t0 = time.perf_counter()
    res = subprocess.run(cmd, capture_output=True, text=True)
    t_rust = time.perf_counter() - t0
    if res.returncode != 0:
        print(res.stdout, res.stderr, file=sys.stderr)
        sys.exit(1)
    print(res.stdout)
    f = json.load(open(out))
    verts = [{k: mat(v) for k, v in vx["generalized_plant"].items()} for vx in f["vertices"]]
    disk = f["design"]["disk_radius_rad_s"]
    g, status, t_total, t_solver, iters = cov_problem(verts, disk)
    tb, status_b, tb_total, tb_solver, iters_b = cov_problem(
        verts, disk, gamma_fixed=(1.0 + f["design"]["backoff"]) * g)
    print(f"rust  hyperlpv synth (end to end, incl. certificate and verification): "
          f"gamma_opt = {f['gamma']:.6f}, gamma_certified = {f['certificates']['synthesis']['claim']['gamma']:.6f}, "
          f"{t_rust:.2f} s")
    print(f"cvxpy+Clarabel change of variables with disk (gamma minimization only): "
          f"gamma = {g:.6f} ({status}, {iters} iterations), {t_total:.2f} s "
          f"(Clarabel {t_solver:.2f} s, cvxpy setup {t_total - t_solver:.2f} s)")
    print(f"cvxpy+Clarabel back-off (maximize t at (1 + eps) gamma): t = {tb:.4e} ({status_b}, "
          f"{iters_b} iterations), {tb_total:.2f} s (Clarabel {tb_solver:.2f} s)")
    base = t_total + tb_total
    print(f"gamma relative difference: {abs(f['gamma'] - g) / g:.2e}; "
          f"baseline synthesis (gamma-min + back-off) {base:.2f} s; "
          f"speed ratio baseline/rust end to end: {base / t_rust:.2f}")


if __name__ == "__main__":
    main()
