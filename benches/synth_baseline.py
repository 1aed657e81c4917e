#!/usr/bin/env python3
"""Like-for-like baselines for `hyperlpv synth`: the SAME LMIs, in the same order, written with
cvxpy + Clarabel the way a Python (dkpy-style) user would, on the SAME data (the generalized
plant read from the controller file the Rust run writes: its vertex `generalized_plant`
matrices, in the synthesis coordinates). Not part of CI.

    .venv-with-cvxpy/bin/python benches/synth_baseline.py --method joint|decoupled [--runs 3]
    .venv-with-cvxpy/bin/python benches/synth_baseline.py --plant PLANT.json

With `--plant` (issue 17, item 4) the decoupled route runs once on a vertex-form plant file
(docs/plant-file.md; the scaling benchmark `benches/scaling.rs --cvxpy` writes one per size and
runs this right after its Rust synthesis), with the file's back-off, kappa and disk; the solve
lines go to stderr and one JSON line (gamma_opt, time, Clarabel time, per solve) to stdout.

Each run is one `hyperlpv synth` (the design file sets `method`) immediately followed by the
Python route of the same method, so both see the same machine load. Per run it prints both
gammas, both times and the ratio; at the end the median and spread over the runs and `uptime`.

Routes (docs/synthesis.md §2-§6, src/synthesis/):

- `joint`: gamma minimization in the change of variables with the disk, all vertices in one
  SDP (`gamma::minimize_gamma`, `LmiForm::ChangeOfVariables`); back-off at (1 + eps) gamma_opt
  in the same joint problem (`backoff::backoff_sdp`); reconstruction (`reconstruct`).
- `decoupled`: gamma minimization in the projection form without the disk (`lmis::
  projection_problem`); back-off in the projection form; one change-of-variables problem per
  vertex with (X, Y) fixed, minimizing gamma_i with the disk (`backoff::vertex_problems`,
  accepted when gamma_i <= gamma_b (1 + 1e-4)); reconstruction.

Times compared: the Rust synthesis time is the time stamp of the CLI's log line
"certificate: solving" (plant assembly, all synthesis solves and the reconstruction; the
certificate and the frozen-T verification come after it and are left out), and the CLI's wall
time end to end is printed too. The Python time is the wall time of building and solving the
cvxpy problems plus the reconstruction. The Rust decoupled route solves its vertex problems on
two threads; the Python route solves them one after the other (as a plain cvxpy script
would), and the Clarabel-only times of both are printed so the difference can be seen.
"""
import argparse
import json
import os
import re
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np
import cvxpy as cp

from scaling_cert_probe import certificate  # the same certificate SDP (benches/)

MARGIN = 1e-8  # SynthesisOptions::margin, strictness margin of every synthesis LMI
ACCEPT = 1e-4  # a vertex gamma_i is accepted at gamma_b (1 + ACCEPT) (backoff::vertex_problems)


def mat(rows):
    return np.array(rows, dtype=float).reshape(len(rows), -1) if rows else np.zeros((0, 0))


def sym(m):
    return 0.5 * (m + m.T)


def null_space(m):
    """Basis of the null space from the eigenvectors of m'm (lti::linalg::null_space)."""
    g = sym(m.T @ m)
    w, v = np.linalg.eigh(g)
    top = max(w.max(), 1e-300)
    return v[:, w <= 1e-12 * top]


def solve(prob, log, name, **extra):
    """Solve with the Rust SdpSettings (200 iterations, tolerances 1e-8, chordal decomposition
    and equilibration on) updated by `extra`; like `Sdp::solve` (docs/synthesis.md §9), a
    NumericalError with equilibration is solved once more without it, and both attempts are
    timed."""
    t0 = time.perf_counter()
    opts = dict(max_iter=200, tol_gap_abs=1e-8, tol_gap_rel=1e-8, tol_feas=1e-8) | extra
    first = 0.0
    try:
        prob.solve(solver=cp.CLARABEL, **opts)
    except cp.error.SolverError:
        first = time.perf_counter() - t0
        name += " [NumericalError; re-solved without equilibration]"
        prob.solve(solver=cp.CLARABEL, equilibrate_enable=False, **opts)
    wall = time.perf_counter() - t0
    st = prob.solver_stats
    log.append((name, prob.status, st.num_iters, wall, st.solve_time + first))
    if prob.status not in ("optimal", "optimal_inaccurate"):
        raise RuntimeError(f"{name}: cvxpy status {prob.status}")
    return wall


def cov_lmis(p, vv, X, Y, g, disk):
    """Change-of-variables bounded-real LMI and disk LMI of one vertex (lmis::cov_problem)."""
    A, B1, B2, C1, C2 = p["A"], p["B1"], p["B2"], p["C1"], p["C2"]
    D11, D12, D21 = p["D11"], p["D12"], p["D21"]
    n, nw, nz = A.shape[0], B1.shape[1], C1.shape[0]
    Ah, Bh, Ch, Dh = vv
    I = np.eye(n)
    ay = A @ Y + B2 @ Ch
    abc = A + B2 @ Dh @ C2
    xa = X @ A + Bh @ C2
    F = cp.bmat([
        [ay + ay.T, (Ah + abc.T).T, (B1 + B2 @ Dh @ D21), (C1 @ Y + D12 @ Ch).T],
        [Ah + abc.T, xa + xa.T, (X @ B1 + Bh @ D21), (C1 + D12 @ Dh @ C2).T],
        [(B1 + B2 @ Dh @ D21).T, (X @ B1 + Bh @ D21).T, -g * np.eye(nw),
         (D11 + D12 @ Dh @ D21).T],
        [C1 @ Y + D12 @ Ch, C1 + D12 @ Dh @ C2, D11 + D12 @ Dh @ D21, -g * np.eye(nz)],
    ])
    k = 2 * n + nw + nz
    cons = [sym_expr(F) << -MARGIN * np.eye(k)]
    if disk is not None:
        s = 1.0 / disk
        top = cp.bmat([[-Y, -I], [-I, -X]])
        off = cp.bmat([[s * ay, s * abc], [s * Ah, s * xa]])
        G = cp.bmat([[top, off], [off.T, top]])
        cons.append(sym_expr(G) << -MARGIN * np.eye(4 * n))
    return cons


def sym_expr(F):
    return 0.5 * (F + F.T)


def vertex_vars(p):
    n, nu, ny = p["A"].shape[0], p["B2"].shape[1], p["C2"].shape[0]
    return (cp.Variable((n, n)), cp.Variable((n, ny)), cp.Variable((nu, n)),
            cp.Variable((nu, ny)))


def projection_lmis(vertices, X, Y, g):
    """Projection (Gahinet-Apkarian) LMIs with R = Y, S = X (lmis::projection_problem)."""
    p0 = vertices[0]
    n = p0["A"].shape[0]
    nw, nz = p0["B1"].shape[1], p0["C1"].shape[0]
    wr = null_space(np.hstack([p0["B2"].T, p0["D12"].T]))
    ws = null_space(np.hstack([p0["C2"], p0["D21"]]))
    kr, ks = wr.shape[1], ws.shape[1]
    nr = np.zeros((n + nz + nw, kr + nw))
    nr[:n + nz, :kr] = wr
    nr[n + nz:, kr:] = np.eye(nw)
    ns = np.zeros((n + nw + nz, ks + nz))
    ns[:n + nw, :ks] = ws
    ns[n + nw:, ks:] = np.eye(nz)
    cons = []
    for p in vertices:
        A, B1, C1, D11 = p["A"], p["B1"], p["C1"], p["D11"]
        ar = A @ Y
        big_r = cp.bmat([[ar + ar.T, Y @ C1.T, B1],
                         [C1 @ Y, -g * np.eye(nz), D11],
                         [B1.T, D11.T, -g * np.eye(nw)]])
        cons.append(sym_expr(nr.T @ big_r @ nr) << -MARGIN * np.eye(kr + nw))
        sa = X @ A
        big_s = cp.bmat([[sa + sa.T, X @ B1, C1.T],
                         [B1.T @ X, -g * np.eye(nw), D11.T],
                         [C1, D11, -g * np.eye(nz)]])
        cons.append(sym_expr(ns.T @ big_s @ ns) << -MARGIN * np.eye(ks + nz))
    return cons


def coupling(X, Y, t=None):
    n = X.shape[0]
    I = np.eye(n)
    if t is None:
        return cp.bmat([[X, I], [I, Y]]) >> MARGIN * np.eye(2 * n)
    return cp.bmat([[X - t * I, I], [I, Y - t * I]]) >> 0


def backoff_cons(X, Y, t, kappa):
    n = X.shape[0]
    return [coupling(X, Y, t), X << kappa * np.eye(n), Y << kappa * np.eye(n)]


def reconstruct(vertices, X, Y, vals):
    """Vertex controllers from I - X Y = N M' (reconstruct::reconstruct)."""
    n = X.shape[0]
    u, s, vt = np.linalg.svd(np.eye(n) - X @ Y)
    sq = np.diag(np.sqrt(s))
    N, M = u @ sq, vt.T @ sq
    mt_inv, n_inv = np.linalg.inv(M.T), np.linalg.inv(N)
    ks = []
    for p, (ah, bh, ch, dk) in zip(vertices, vals):
        A, B2, C2 = p["A"], p["B2"], p["C2"]
        ck = (ch - dk @ C2 @ Y) @ mt_inv
        bk = n_inv @ (bh - X @ B2 @ dk)
        ak = n_inv @ (ah - X @ (A - B2 @ dk @ C2) @ Y - bh @ C2 @ Y - X @ B2 @ ch) @ mt_inv
        ks.append((ak, bk, ck, dk))
    return ks, float(np.sqrt(s.max() / s.min()))


def closed_loop(p, k):
    """The closed loop w -> z of plant p (D22 = 0) and controller k (lti::lft_lower)."""
    ak, bk, ck, dk = k
    A, B1, B2, C1, C2 = p["A"], p["B1"], p["B2"], p["C1"], p["C2"]
    D11, D12, D21 = p["D11"], p["D12"], p["D21"]
    return {"A": np.block([[A + B2 @ dk @ C2, B2 @ ck], [bk @ C2, ak]]),
            "B": np.vstack([B1 + B2 @ dk @ D21, bk @ D21]),
            "C": np.hstack([C1 + D12 @ dk @ C2, D12 @ ck]),
            "D": D11 + D12 @ dk @ D21}


def closed_loop_abscissa(p, k):
    """max Re of the closed loop of plant p (D22 = 0) and controller k (lft_lower)."""
    return float(np.linalg.eigvals(closed_loop(p, k)["A"]).real.max())


def joint_route(vertices, design, log):
    """gamma minimization and back-off in the joint change of variables with the disk."""
    n = vertices[0]["A"].shape[0]
    disk = design["disk_radius_rad_s"]
    X = cp.Variable((n, n), symmetric=True)
    Y = cp.Variable((n, n), symmetric=True)
    g = cp.Variable()
    cons = []
    for p in vertices:
        cons += cov_lmis(p, vertex_vars(p), X, Y, g, disk)
    cons.append(coupling(X, Y))
    solve(cp.Problem(cp.Minimize(g), cons), log, "gamma minimization (change of variables)")
    gamma_opt = float(g.value)
    gb = (1.0 + design["backoff"]) * gamma_opt
    X = cp.Variable((n, n), symmetric=True)
    Y = cp.Variable((n, n), symmetric=True)
    t = cp.Variable()
    cons, vvs = [], []
    for p in vertices:
        vv = vertex_vars(p)
        vvs.append(vv)
        cons += cov_lmis(p, vv, X, Y, gb, disk)
    cons += backoff_cons(X, Y, t, design["kappa"])
    solve(cp.Problem(cp.Maximize(t), cons), log, "back-off (change of variables)")
    vals = [tuple(v.value for v in vv) for vv in vvs]
    return gamma_opt, gb, float(t.value), sym(X.value), sym(Y.value), vals, [gb] * len(vertices)


def decoupled_route(vertices, design, log):
    """Projection-form gamma minimization and back-off, then one vertex problem per vertex."""
    n = vertices[0]["A"].shape[0]
    disk = design["disk_radius_rad_s"]
    X = cp.Variable((n, n), symmetric=True)
    Y = cp.Variable((n, n), symmetric=True)
    g = cp.Variable()
    cons = projection_lmis(vertices, X, Y, g) + [coupling(X, Y)]
    solve(cp.Problem(cp.Minimize(g), cons), log, "gamma minimization (projection)")
    gamma_opt = float(g.value)
    gb = (1.0 + design["backoff"]) * gamma_opt
    X = cp.Variable((n, n), symmetric=True)
    Y = cp.Variable((n, n), symmetric=True)
    t = cp.Variable()
    cons = projection_lmis(vertices, X, Y, gb) + backoff_cons(X, Y, t, design["kappa"])
    solve(cp.Problem(cp.Maximize(t), cons), log, "back-off (projection)")
    xv, yv = sym(X.value), sym(Y.value)
    vals, gis = [], []
    for i, p in enumerate(vertices):
        vv = vertex_vars(p)
        gi = cp.Variable()
        # Clarabel's default static regularization (1e-8, as in the Rust solves) ends this
        # cvxpy problem with NumericalError at a relative gap of about 1e-4, with and without
        # equilibration (measured on the default design); 1e-7 solves it. The baseline uses
        # 1e-7 from the start, so no failed attempt is timed.
        solve(cp.Problem(cp.Minimize(gi), cov_lmis(p, vv, xv, yv, gi, disk)), log,
              f"vertex {i} controller variables (X, Y fixed)",
              static_regularization_constant=1e-7)
        if gi.value > gb * (1.0 + ACCEPT):
            raise RuntimeError(f"vertex {i}: gamma_i {gi.value} above gamma_b {gb}; the Rust "
                               "route would fall back to the joint back-off")
        vals.append(tuple(v.value for v in vv))
        gis.append(float(gi.value))
    return gamma_opt, gb, float(t.value), xv, yv, vals, gis


def run_rust(exe, method, design_toml):
    out = os.path.join(tempfile.mkdtemp(), "controller.json")
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1")
    t0 = time.perf_counter()
    res = subprocess.run([exe, "synth", "--config", design_toml, "--out", out],
                         capture_output=True, text=True, env=env)
    wall = time.perf_counter() - t0
    if res.returncode != 0:
        print(res.stdout, res.stderr, file=sys.stderr)
        sys.exit(1)
    m = re.search(r"\[\s*([0-9.]+) s\] certificate: solving", res.stderr)
    t_syn = float(m.group(1))
    m = re.search(r"\[\s*([0-9.]+) s\] certificate: gamma_certified", res.stderr)
    t_cert = float(m.group(1))
    m = re.search(r"gamma_certified \(closed-loop LMI, checked\)\s+([0-9.]+)", res.stdout)
    gamma_cert = float(m.group(1)) if m else float("nan")
    clarabel = sum(float(x) for x in re.findall(
        r"solver: (?!certificate|fmu_).*? in \d+ iterations, ([0-9.]+) s", res.stdout))
    return json.load(open(out)), wall, t_syn, clarabel, (t_cert, gamma_cert)


def spread(xs):
    med = statistics.median(xs)
    return f"median {med:.2f} (min {min(xs):.2f}, max {max(xs):.2f}, spread " \
           f"{(max(xs) - min(xs)) / med * 100:.0f}%)"


def plant_file_problem(path):
    """Vertices and design of a vertex-form plant file (docs/plant-file.md §1-§2), in the
    dictionaries `decoupled_route` takes; the defaults are the file's (§2)."""
    f = json.load(open(path))
    if f.get("format") != "hyperlpv-plant" or f.get("form") != "vertex":
        raise ValueError(f"{path}: not a vertex-form hyperlpv-plant file")
    syn = f.get("synthesis") or {}
    if syn.get("method", "quadratic") != "quadratic":
        raise ValueError(f"{path}: synthesis.method must be quadratic")
    verts = [{k: mat(v) for k, v in pt.items() if k != "parameters"} for pt in f["points"]]
    disk = (syn.get("pole_region") or {}).get("disk_radius_rad_s")
    design = {"disk_radius_rad_s": disk, "backoff": syn.get("backoff_factor", 1.05) - 1.0,
              "kappa": syn.get("kappa", 1e4)}
    return verts, design


def plant_main(path):
    """One decoupled-route run on a plant file; one JSON line on stdout (module docs)."""
    verts, design = plant_file_problem(path)
    log = []
    t0 = time.perf_counter()
    row = {"route": "cvxpy + Clarabel, decoupled", "states": int(verts[0]["A"].shape[0]),
           "vertices": len(verts)}
    try:
        g, gb, t, xv, yv, vals, gis = decoupled_route(verts, design, log)
        ks, cond = reconstruct(verts, xv, yv, vals)
        sa = max(closed_loop_abscissa(p, k) for p, k in zip(verts, ks))
        row |= {"ok": bool(sa < 0.0), "gamma_opt": g, "gamma_backoff": gb, "gamma_i": gis,
                "cond_m": cond, "closed_loop_max_re": sa}
        if not sa < 0.0:
            row["error"] = f"closed loop not stable (max Re {sa:e})"
    except Exception as e:  # a solver status or a rejected vertex: reported, not swallowed
        row |= {"ok": False, "error": f"{type(e).__name__}: {e}"}
    row |= {"seconds": time.perf_counter() - t0, "clarabel_s": sum(r[4] for r in log),
            "solves": [{"problem": n, "status": s, "iterations": i, "wall_s": w,
                        "clarabel_s": c} for n, s, i, w, c in log]}
    for name, status, iters, wall, st in log:
        print(f"  cvxpy {name:<45} {status} in {iters} iterations, {wall:.2f} s "
              f"(Clarabel {st:.2f} s)", file=sys.stderr)
    print(json.dumps(row))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--exe", default="target/release/hyperlpv")
    ap.add_argument("--method", choices=["joint", "decoupled"])
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--plant", help="a vertex-form plant file: one decoupled run on it")
    ap.add_argument("--certificate", action="store_true",
                    help="also solve the closed-loop certificate SDP of docs/synthesis.md §7 "
                         "on the cvxpy route's controllers (benches/scaling_cert_probe.py) and "
                         "compare with Rust's time up to its certificate line")
    args = ap.parse_args()
    if args.plant is not None:
        plant_main(args.plant)
        return
    if args.method is None:
        ap.error("the following arguments are required: --method")
    design_toml = os.path.join(tempfile.mkdtemp(), "design.toml")
    with open(design_toml, "w") as fh:
        fh.write(f'method = "{args.method}"\n')
    route = joint_route if args.method == "joint" else decoupled_route
    rows = []
    rows_cert = []
    for run in range(args.runs):
        load = os.getloadavg()[0]
        f, t_rust_wall, t_rust, rust_clarabel, (t_rust_cert, gr) = run_rust(
            args.exe, args.method, design_toml)
        verts = [{k: mat(v) for k, v in vx["generalized_plant"].items()} for vx in f["vertices"]]
        log = []
        t0 = time.perf_counter()
        g, gb, t, xv, yv, vals, gis = route(verts, f["design"] | {"kappa": 1e4}, log)
        ks, cond = reconstruct(verts, xv, yv, vals)
        t_py = time.perf_counter() - t0
        sa = max(closed_loop_abscissa(p, k) for p, k in zip(verts, ks))
        py_clarabel = sum(r[4] for r in log)
        rel = abs(f["gamma"] - g) / f["gamma"]
        print(f"run {run} ({args.method}, load average {load:.2f} before the run):")
        print(f"  rust  hyperlpv synth: gamma_opt = {f['gamma']:.6f}; synthesis {t_rust:.2f} s "
              f"(Clarabel {rust_clarabel:.2f} s summed over solves), end to end incl. "
              f"certificate and verification {t_rust_wall:.2f} s")
        for name, status, iters, wall, st in log:
            print(f"  cvxpy {name:<45} {status} in {iters} iterations, {wall:.2f} s "
                  f"(Clarabel {st:.2f} s)")
        print(f"  cvxpy route: gamma_opt = {g:.6f}, gamma_b = {gb:.6f}, t = {t:.4e}, gamma_i = "
              f"{', '.join(f'{x:.6f}' for x in gis)}, cond(M) = {cond:.3e}, closed-loop max Re "
              f"= {sa:.4e}; {t_py:.2f} s (Clarabel {py_clarabel:.2f} s)")
        print(f"  gamma_opt relative difference {rel:.2e}; ratio python/rust (synthesis) "
              f"{t_py / t_rust:.2f}")
        if not rel <= 5e-3:
            print("  FAIL: gammas differ by more than 0.5%", file=sys.stderr)
            sys.exit(1)
        if args.certificate:
            loops = [closed_loop(p, k) for p, k in zip(verts, ks)]
            status, gc, iters, t_cert = certificate(loops)
            print(f"  cvxpy certificate: {status} in {iters} iterations, gamma {gc:.6f} (not "
                  f"checked in f64), {t_cert:.2f} s; rust gamma_certified {gr:.6f}; with the "
                  f"certificate: python {t_py + t_cert:.2f} s, rust {t_rust_cert:.2f} s, ratio "
                  f"{(t_py + t_cert) / t_rust_cert:.2f}")
            rows_cert.append((t_py + t_cert) / t_rust_cert)
        if not sa < 0.0:
            print("  FAIL: the cvxpy route's closed loop is not stable", file=sys.stderr)
            sys.exit(1)
        rows.append((t_rust, t_py, t_py / t_rust, t_rust_wall, rust_clarabel, py_clarabel))
    cols = list(zip(*rows))
    print(f"summary over {args.runs} runs ({args.method}):")
    print(f"  rust synthesis       {spread(cols[0])} s")
    print(f"  rust end to end      {spread(cols[3])} s")
    print(f"  python synthesis     {spread(cols[1])} s")
    print(f"  ratio python/rust    {spread(cols[2])}")
    if rows_cert:
        print(f"  ratio with the certificate on both sides {spread(rows_cert)}")
    print(f"  Clarabel only: rust {spread(cols[4])} s, python {spread(cols[5])} s")
    print("  uptime:", subprocess.run(["uptime"], capture_output=True, text=True).stdout.strip())


if __name__ == "__main__":
    main()
