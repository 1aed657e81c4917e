#!/usr/bin/env python3
"""The certificate SDP of docs/synthesis.md §7 (min gamma, one P for every vertex closed loop,
margin 1e-9) on closed loops written by `benches/scaling.rs` (`HYPERLPV_SCALING_LOOPS_OUT`),
solved in cvxpy + Clarabel with its default settings and with a larger static regularization:
the diagnosis of the 8 x 3 certificate (docs/scaling.md §3). Not part of CI.

    .venv-with-cvxpy/bin/python benches/scaling_cert_probe.py target/loops_8x3.json [K]

K: certify only the first K loops (default all).
"""
import json
import sys
import time

import cvxpy as cp
import numpy as np

MARGIN = 1e-9  # CertifyOptions::margin


def certificate(loops, **opts):
    n = loops[0]["A"].shape[0]
    P = cp.Variable((n, n), symmetric=True)
    g = cp.Variable()
    cons = [P >> MARGIN * np.eye(n)]
    for s in loops:
        A, B, C, D = s["A"], s["B"], s["C"], s["D"]
        m, p = B.shape[1], C.shape[0]
        F = cp.bmat([[A.T @ P + P @ A, P @ B, C.T],
                     [B.T @ P, -g * np.eye(m), D.T],
                     [C, D, -g * np.eye(p)]])
        cons.append(0.5 * (F + F.T) << -MARGIN * np.eye(n + m + p))
    prob = cp.Problem(cp.Minimize(g), cons)
    t0 = time.perf_counter()
    try:
        prob.solve(solver=cp.CLARABEL, max_iter=200, tol_gap_abs=1e-8, tol_gap_rel=1e-8,
                   tol_feas=1e-8, **opts)
        status = prob.status
    except cp.error.SolverError as e:
        status = f"SolverError ({e})"
    st = prob.solver_stats
    return status, (g.value if g.value is not None else float("nan")), \
        (st.num_iters if st else None), time.perf_counter() - t0


def main():
    data = json.load(open(sys.argv[1]))
    loops = [{k: np.array(v, dtype=float) for k, v in s.items()} for s in data["loops"]]
    if len(sys.argv) > 2:
        loops = loops[:int(sys.argv[2])]
    n = loops[0]["A"].shape[0]
    print(f"{len(loops)} closed loops, {n} states, max |A| "
          f"{max(np.abs(s['A']).max() for s in loops):.3e}, max Re of the poles "
          f"{max(np.linalg.eigvals(s['A']).real.max() for s in loops):.3e}")
    for name, opts in [("Clarabel defaults", {}),
                       ("static regularization 1e-7", {"static_regularization_constant": 1e-7}),
                       ("no equilibration", {"equilibrate_enable": False})]:
        status, g, iters, wall = certificate(loops, **opts)
        print(f"  {name:<28} {status} after {iters} iterations, gamma {g:.6f}, {wall:.1f} s")


if __name__ == "__main__":
    main()
