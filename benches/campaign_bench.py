"""Campaign throughput (issue 16 item 5, docs/campaign.md §9): N samples of the 10 s scenario
through the campaign's own code path, serially in one process and on LocalCluster(2 workers),
at 10 ms and 1 ms communication steps, with where the time goes.

    OPENBLAS_NUM_THREADS=1 .venv/bin/python benches/campaign_bench.py \
        [--samples 10000] [--samples-1ms 1000] [--fmu target/fmu/HypersonicLPV.fmu]

The campaign runs its C stepping loop (python/hyperlpv_campaign/_batch.c); the split also
times the Python stepping loop (`native=False`) for comparison.

Time split (per sample, one process):
- FMU stepping: the stepping loop's time minus the Python + ctypes cost, estimated by the same
  loop with each FMU call replaced by fmi2GetReal of zero variables (an FMI call that does no
  work beyond its entry checks; so the estimate of Python + ctypes is slightly high and the
  FMU's share slightly low);
- Python overhead: with the Python loop, that estimate; with the C loop, what remains of the
  per-sample time after the FMU stepping (inputs, reset, initialization, metrics, ctypes);
- Dask overhead: workers x wall - sum of the task compute times (scheduling, transfers, idle
  tails), plus the cluster's start and stop, reported apart.
The machine is shared: `uptime` is recorded before and after each measurement; ratios measured
under load are only indicative. Writes target/bench/campaign_bench.json.
"""

from __future__ import annotations

import argparse
import ctypes
import json
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from hyperlpv_campaign import runner
from hyperlpv_campaign.config import PARAMETERS, Distribution
from hyperlpv_campaign.fmu import FmuCache, fmu_sha256
from hyperlpv_campaign.scenario import Scenario

ROOT = Path(__file__).resolve().parents[1]


def uptime() -> str:
    return subprocess.run(["uptime"], capture_output=True, text=True).stdout.strip()


class _Campaign:
    """The minimal campaign the runner needs: scenario only (parameters drawn below)."""

    def __init__(self, scenario):
        self.scenario = scenario


def parameters(n: int, seed: int = 1) -> np.ndarray:
    """Deltas uniform on [-1, 1], ramps from [0, 1000] degF at [100, 400] degF/s."""
    d = {k: Distribution("uniform", -1.0, 1.0) for k in PARAMETERS[:3]}
    d["temperature_start_degF"] = Distribution("uniform", 0.0, 1000.0)
    d["temperature_rate_degF_per_s"] = Distribution("uniform", 100.0, 400.0)
    u = np.random.Generator(np.random.PCG64(seed)).random((n, 5))
    return np.column_stack([d[k].low + (d[k].high - d[k].low) * u[:, j]
                            for j, k in enumerate(PARAMETERS)])


def split(fmu_bytes, scenario, p, reps=20) -> dict:
    """Per-sample time split in one process (see the module doc), in CPU seconds of this
    process (time.process_time), which the machine's load inflates far less than wall time."""
    cache = FmuCache()
    digest = fmu_sha256(fmu_bytes)  # once: hashing 2.8 MB costs milliseconds
    fmu = cache.get(digest, fmu_bytes)
    d = scenario.elevon_cmd()
    f, c = fmu.f, fmu.component
    n = scenario.n_steps
    h = scenario.step_s
    t_full = t_py = t_loop = t_null = 0.0
    assert fmu.native, "the C stepping loop is not built (pip install ./python)"
    y = (ctypes.c_double * 4)()
    u = (ctypes.c_double * 2)()
    for i in range(min(reps, len(p))):
        q = p[i]
        inputs = scenario.inputs(q[3], q[4], d)
        t0 = time.process_time()
        runner.run_batch(fmu_bytes, digest, scenario, [0], q[None, :], cache)
        t_full += time.process_time() - t0
        t0 = time.process_time()
        fmu.simulate(q[:3], inputs, native=False)
        t_py += time.process_time() - t0
        # the bare stepping loop (inputs, step, outputs)
        f["fmi2Reset"](c)
        f["fmi2SetupExperiment"](c, 0, 0.0, 0.0, 1, n * h)
        f["fmi2EnterInitializationMode"](c)
        f["fmi2ExitInitializationMode"](c)
        temps, cmds = inputs.temperature.tolist(), inputs.elevon_cmd.tolist()
        sr, ds, gr, vin, vout = f["fmi2SetReal"], f["fmi2DoStep"], f["fmi2GetReal"], \
            fmu._vr_in, fmu._vr_out
        t0 = time.process_time()
        for k in range(n):
            u[0] = temps[k]
            u[1] = cmds[k]
            sr(c, vin, 2, u)
            ds(c, k * h, h, 1)
            gr(c, vout, 4, y)
        t_loop += time.process_time() - t0
        t0 = time.process_time()
        for k in range(n):
            u[0] = temps[k]
            u[1] = cmds[k]
            gr(c, vin, 0, u)
            gr(c, vin, 0, u)
            gr(c, vout, 0, y)
        t_null += time.process_time() - t0
    cache.close()
    reps = min(reps, len(p))
    full, py, loop, null = t_full / reps, t_py / reps, t_loop / reps, t_null / reps
    return {"per_sample_c_loop_s": full, "per_sample_python_loop_s": py,
            "fmu_stepping_s": loop - null, "python_loop_ctypes_overhead_s": null,
            "c_loop_other_python_s": full - (loop - null),
            "python_stepping_loop_s": loop, "null_call_loop_s": null,
            "uptime": uptime()}


def serial(fmu_bytes, scenario, p) -> dict:
    before = uptime()
    ex = runner.Executor(fmu_bytes, fmu_sha256(fmu_bytes), None)
    c0, t0 = time.process_time(), time.perf_counter()
    rows = ex.map_batches(scenario, p, 250)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    ex.close()
    assert all(r.ok for r in rows)
    return {"samples": len(p), "wall_s": wall, "cpu_s": cpu, "samples_per_s": len(p) / wall,
            "uptime_before": before, "uptime_after": uptime(), "rows": rows}


def cluster(fmu_bytes, scenario, p, workers=2) -> dict:
    from distributed import Client
    before = uptime()
    t0 = time.perf_counter()
    lc = runner.local_cluster(workers)
    client = Client(lc)
    t_start = time.perf_counter() - t0
    t0 = time.perf_counter()
    ex = runner.Executor(fmu_bytes, fmu_sha256(fmu_bytes), client)
    t_ship = time.perf_counter() - t0
    bs = runner.default_batch_size(len(p), workers)
    from distributed import get_task_stream
    def cpu():  # CPU seconds of each worker process (the load-independent cost)
        import psutil
        t = psutil.Process().cpu_times()
        return t.user + t.system
    cpu0 = client.run(cpu)
    with get_task_stream(client) as ts:
        t0 = time.perf_counter()
        rows = ex.map_batches(scenario, p, bs)
        wall = time.perf_counter() - t0
    cpu1 = client.run(cpu)
    worker_cpu = sum(cpu1[w] - cpu0[w] for w in cpu0)
    compute = sum(sum(s["stop"] - s["start"] for s in t["startstops"] if s["action"] == "compute")
                  for t in ts.data)
    t0 = time.perf_counter()
    client.close()
    lc.close()
    t_stop = time.perf_counter() - t0
    assert all(r.ok for r in rows)
    return {"samples": len(p), "workers": workers, "batch_size": bs, "wall_s": wall,
            "samples_per_s": len(p) / wall, "cluster_start_s": t_start,
            "register_and_scatter_s": t_ship, "cluster_stop_s": t_stop,
            "total_with_start_stop_s": t_start + t_ship + wall + t_stop,
            "task_compute_s": compute, "worker_cpu_s": worker_cpu, "dask_overhead_s": workers * wall - compute,
            "uptime_before": before, "uptime_after": uptime(), "rows": rows}


def case(fmu_bytes, step, n, log) -> dict:
    scenario = Scenario(step, round(10.0 / step), "step", 0.1, 0.0, 0.0)
    p = parameters(n)
    out = {"step_s": step, "samples": n}
    out["split"] = split(fmu_bytes, scenario, p)
    log(f"[h = {step}] split per sample: {out['split']}")
    s = serial(fmu_bytes, scenario, p)
    log(f"[h = {step}] serial: {n} samples in {s['wall_s']:.1f} s "
        f"({s['samples_per_s']:.1f}/s, cpu {s['cpu_s']:.1f} s); {s['uptime_after']}")
    cl = cluster(fmu_bytes, scenario, p)
    log(f"[h = {step}] LocalCluster(2): {n} samples in {cl['wall_s']:.1f} s "
        f"({cl['samples_per_s']:.1f}/s), with start/stop {cl['total_with_start_stop_s']:.1f} s, "
        f"dask overhead {cl['dask_overhead_s']:.1f} worker-s; {cl['uptime_after']}")
    same = all(a.values == b.values for a, b in zip(s.pop("rows"), cl.pop("rows")))
    # the ratio two free cores would give: serial CPU per sample against worker CPU per
    # sample spread over 2 workers (ignores the client and scheduler processes)
    cpu_bound = 2 * s["cpu_s"] / cl["worker_cpu_s"]
    log(f"[h = {step}] CPU: serial {s['cpu_s']:.1f} s, workers {cl['worker_cpu_s']:.1f} s "
        f"-> CPU-bound 2-worker ratio {cpu_bound:.2f}x")
    out.update(serial=s, cluster=cl, speedup=s["wall_s"] / cl["wall_s"],
               cpu_bound_speedup=cpu_bound,
               identical_results=same)
    log(f"[h = {step}] speed-up {out['speedup']:.2f}x, identical results: {same}")
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, default=10000)
    ap.add_argument("--samples-1ms", type=int, default=1000)
    ap.add_argument("--split-only", action="store_true",
                    help="only the per-sample time split (no serial/cluster runs)")
    ap.add_argument("--fmu", default=str(ROOT / "target" / "fmu" / "HypersonicLPV.fmu"))
    ap.add_argument("--out", default=str(ROOT / "target" / "bench" / "campaign_bench.json"))
    a = ap.parse_args()
    fmu_bytes = Path(a.fmu).read_bytes()
    log = lambda m: print(m, flush=True)  # noqa: E731
    if a.split_only:
        for step in (0.01, 0.001):
            sc = Scenario(step, round(10.0 / step), "step", 0.1, 0.0, 0.0)
            log(f"[h = {step}] split per sample (CPU s): {split(fmu_bytes, sc, parameters(20))}")
        return
    res = {"cpu_count": os.cpu_count(), "python": sys.version.split()[0],
           "cases": [case(fmu_bytes, 0.01, a.samples, log),
                     case(fmu_bytes, 0.001, a.samples_1ms, log)]}
    Path(a.out).parent.mkdir(parents=True, exist_ok=True)
    Path(a.out).write_text(json.dumps(res, indent=2) + "\n")
    log(f"wrote {a.out}")


if __name__ == "__main__":
    main()
