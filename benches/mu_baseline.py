#!/usr/bin/env python3
"""cvxpy baseline for the mixed-mu D-G upper bound (issue 5 acceptance).

Reads target/mu_baseline_input.json written by `cargo bench --bench mu_sweep` (10
frequencies of the benchmark system: M (7 x 8) and the Rust upper bounds), recomputes the
same bound independently with cvxpy (complex Hermitian variables, Clarabel), by plain
bisection on beta over feasibility problems

    M* D M + j (G M - M* G) - beta^2 D <= 0,   D >= I   (D, G structured as in docs/analysis.md §2)

to 1e-5 relative, and prints both times and the agreement (acceptance: within 1 %).
M is zero-padded to 8 x 8 exactly as in the Rust code (the 2 x 3 full block becomes 3 x 3).

Run: /tmp/venvtest/bin/python benches/mu_baseline.py [path/to/input.json]
"""
import json
import os
import sys
import time

import cvxpy as cp
import numpy as np


def pad(m, blocks):
    """Zero-pad M (rows = sum block rows, cols = sum block cols) to the square problem."""
    sizes = [max(r, c) for (_, r, c) in blocks]
    n = sum(sizes)
    out = np.zeros((n, n), dtype=complex)
    ro = np.cumsum([0] + [r for (_, r, _) in blocks])
    co = np.cumsum([0] + [c for (_, _, c) in blocks])
    po = np.cumsum([0] + sizes)
    for i, (_, ri, _) in enumerate(blocks):
        for j, (_, _, cj) in enumerate(blocks):
            out[po[i]:po[i] + ri, po[j]:po[j] + cj] = m[ro[i]:ro[i] + ri, co[j]:co[j] + cj]
    return out, sizes


def feasible(mp, blocks, sizes, beta):
    n = mp.shape[0]
    dblocks, gblocks = [], []
    for (kind, _, _), k in zip(blocks, sizes):
        if kind == "full":
            d = cp.Variable(nonneg=True)
            dblocks.append(d * np.eye(k))
            gblocks.append(np.zeros((k, k)))
        else:
            d = cp.Variable((k, k), hermitian=True)
            dblocks.append(d)
            if kind == "real":
                gblocks.append(cp.Variable((k, k), hermitian=True))
            else:
                gblocks.append(np.zeros((k, k)))
    D = cp.bmat([[dblocks[i] if i == j else np.zeros((sizes[i], sizes[j]))
                  for j in range(len(sizes))] for i in range(len(sizes))])
    G = cp.bmat([[gblocks[i] if i == j else np.zeros((sizes[i], sizes[j]))
                  for j in range(len(sizes))] for i in range(len(sizes))])
    mh = mp.conj().T
    lmi = mh @ D @ mp + 1j * (G @ mp - mh @ G) - beta ** 2 * D
    lmi = 0.5 * (lmi + lmi.H)
    cons = [lmi << 0, D >> np.eye(n)]
    prob = cp.Problem(cp.Minimize(0), cons)
    try:
        prob.solve(solver=cp.CLARABEL)
    except cp.error.SolverError:
        return False
    return prob.status in ("optimal", "optimal_inaccurate")


def upper_bound(m, blocks, rel_tol=1e-5):
    mp, sizes = pad(m, blocks)
    hi = np.linalg.norm(mp, 2) * (1 + 1e-9)  # D = I, G = 0
    lo = 0.0
    while hi - lo > rel_tol * hi:
        mid = 0.5 * (lo + hi)
        if feasible(mp, blocks, sizes, mid):
            hi = mid
        else:
            lo = mid
    return hi


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    path = sys.argv[1] if len(sys.argv) > 1 else os.path.join(
        here, "..", "target", "mu_baseline_input.json")
    data = json.load(open(path))
    blocks = [tuple(b) for b in data["blocks"]]
    t0 = time.time()
    worst = 0.0
    print(f"{'w rad/s':>10} {'rust sweep':>12} {'rust tight':>12} {'cvxpy':>12} {'rel diff':>10}")
    for p in data["points"]:
        m = np.array(p["re"]) + 1j * np.array(p["im"])
        ub = upper_bound(m, blocks)
        rel = abs(p["upper_sweep"] - ub) / ub
        worst = max(worst, rel)
        print(f"{p['w']:10.4e} {p['upper_sweep']:12.6f} {p['upper_tight']:12.6f} {ub:12.6f} {rel:10.2e}")
    t_py = time.time() - t0
    print(f"cvxpy (bisection, Clarabel), 10 frequencies: {t_py:.2f} s")
    print(f"rust sweep, 2 x 200 frequencies + refinement: "
          f"{data['rust_sweep_seconds_sequential']:.2f} s sequential, "
          f"{data['rust_sweep_seconds_two_threads']:.2f} s in two threads")
    print(f"worst relative difference (rust sweep vs cvxpy): {worst:.2e} "
          f"({'PASS' if worst <= 0.01 else 'FAIL'}: acceptance 1 %)")
    return 0 if worst <= 0.01 else 1


if __name__ == "__main__":
    sys.exit(main())
