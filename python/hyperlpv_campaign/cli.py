"""`hyperlpv-campaign CAMPAIGN.toml [--samples N] [--workers N] [--scheduler ADDR] [--out DIR]
[--worst-case] ...` (docs/campaign.md). Parses arguments, runs, prints; the logic lives in the
other modules."""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

import numpy as np

from . import bounds, output, runner, sampling
from .config import PARAMETERS, CampaignError, load
from .fmu import FmuCache, FmuError, check_fmu_bytes, fmu_sha256
from .metrics import METRICS


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="hyperlpv-campaign",
        description="Monte Carlo and worst-case campaigns of the HypersonicLPV FMU on Dask "
                    "(docs/campaign.md).")
    p.add_argument("campaign", help="campaign TOML (paths in it are relative to it)")
    p.add_argument("--samples", type=int, help="sample count (overrides the file)")
    p.add_argument("--workers", type=int,
                   help="LocalCluster workers (default: the local cores); ignored with --scheduler")
    p.add_argument("--scheduler", metavar="ADDR",
                   help="use an existing Dask scheduler, e.g. tcp://HOST:8786")
    p.add_argument("--serial", action="store_true",
                   help="run in this process without Dask (reference and benchmarks)")
    p.add_argument("--batch-size", type=int, help="samples per Dask task (default: about "
                   "four tasks per worker, at most 250)")
    p.add_argument("--worst-case", action="store_true",
                   help="worst-case search (differential evolution) instead of Monte Carlo")
    p.add_argument("--out", default="campaign-results", metavar="DIR",
                   help="output directory (default ./campaign-results)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--no-figure", action="store_true", help="do not write figure.png")
    return p


def _client(args):
    if args.serial:
        return None, None, "serial (this process, no Dask)"
    from distributed import Client
    if args.scheduler:
        return Client(args.scheduler, timeout="30s"), None, args.scheduler
    n = args.workers or os.cpu_count() or 1
    cluster = runner.local_cluster(n)
    return Client(cluster), cluster, f"LocalCluster({n} workers)"


def _worst(rows):
    ok = [r for r in rows if r.ok]
    return max(ok, key=lambda r: (r.values[0], -r.index)) if ok else None


def run(args) -> dict:
    """Run the campaign described by parsed arguments; returns the summary."""
    campaign = load(args.campaign)
    n = args.samples if args.samples is not None else campaign.samples
    if n < 1:
        raise CampaignError(f"--samples must be >= 1, got {n}")
    if args.batch_size is not None and args.batch_size < 1:
        raise CampaignError(f"--batch-size must be >= 1, got {args.batch_size}")
    if args.workers is not None and args.workers < 1:
        raise CampaignError(f"--workers must be >= 1, got {args.workers}")
    fmu_bytes = campaign.fmu_path.read_bytes()
    check_fmu_bytes(fmu_bytes, str(campaign.fmu_path))
    digest = fmu_sha256(fmu_bytes)
    cf = bounds.controller_file(fmu_bytes)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)

    client, cluster, where = _client(args)
    executor = runner.Executor(fmu_bytes, digest, client,
                               progress=not args.no_progress and client is not None)
    try:
        nominal_p = sampling.nominal(campaign)
        if args.worst_case:
            wc = runner.worst_case(campaign, executor)
            rows, wall = wc.evaluations, wc.wall_s
            [nominal] = executor.map_batches(campaign.scenario, nominal_p[None, :], 1)
            nominal.index = -1
            batch_size = None
        else:
            params = sampling.draw(campaign, n)
            res = runner.monte_carlo(campaign, executor, params, nominal_p, args.batch_size)
            rows, wall, nominal, batch_size = res.rows, res.wall_s, res.nominal, res.batch_size
        workers = executor.workers
    finally:
        executor.close()
        if client is not None:
            client.close()
        if cluster is not None:
            cluster.close()

    output.write_rows(out / "results.csv", rows)
    worst = _worst(rows)
    failed = [r for r in rows if not r.ok]
    gi = METRICS.index("l2_gain")
    cmp = bounds.compare(cf, rows, nominal, gi)
    summary = {
        "mode": "worst_case" if args.worst_case else "monte_carlo",
        "campaign": str(Path(args.campaign).resolve()),
        "fmu_sha256": digest,
        "seed": campaign.seed,
        "samples": len(rows),
        "failed": len(failed),
        "failed_examples": [{"sample": r.index, "message": r.message} for r in failed[:5]],
        "communication_step_s": campaign.scenario.step_s,
        "stop_time_s": campaign.scenario.n_steps * campaign.scenario.step_s,
        "worst_peak_error_rad": worst.values[0] if worst else None,
        "worst_sample": worst.index if worst else None,
        "worst_parameters": dict(zip(PARAMETERS, worst.parameters)) if worst else None,
        "worst_metrics": dict(zip(METRICS, worst.values)) if worst else None,
        "max_l2_gain": max((r.values[gi] for r in rows if r.ok), default=None),
        "nominal": {"parameters": dict(zip(PARAMETERS, nominal.parameters)),
                    "ok": nominal.ok, "message": nominal.message or None,
                    "metrics": dict(zip(METRICS, nominal.values))},
        "gamma_certified": bounds.gamma_certified(cf),
        "gamma_robust": cf.get("gamma_robust"),
        "physical_loop_l2_bound": cmp["physical_loop_bound"]["value"],
        "bounds": cmp,
        "execution": where,
        "workers": workers,
        "batch_size": batch_size,
        "wall_seconds": wall,
        "samples_per_second": len(rows) / wall if wall > 0 else None,
    }
    if args.worst_case:
        summary["worst_case"] = {
            "optimizer": "scipy.optimize.differential_evolution (best1bin, deferred updating, "
                         "no polish)",
            "maxiter": campaign.worst_case.maxiter, "popsize": campaign.worst_case.popsize,
            "seed": campaign.worst_case.seed, "nfev": wc.nfev, "nit": wc.nit,
            "message": wc.message, "x": dict(zip(PARAMETERS, map(float, wc.x))),
            "peak_error_rad": wc.peak_error_rad}
    output.write_json(out / "summary.json", summary)

    if not args.no_figure and worst is not None and nominal.ok:
        from . import figure
        cache = FmuCache()
        try:
            wt = runner.trajectory(fmu_bytes, digest, campaign.scenario, worst.parameters, cache)
            nt = runner.trajectory(fmu_bytes, digest, campaign.scenario, nominal.parameters,
                                   cache)
        finally:
            cache.close()
        ok = [r for r in rows if r.ok]
        figure.write(out / "figure.png", np.array([r.values[gi] for r in ok]),
                     np.array([r.values[0] for r in ok]), cmp["physical_loop_bound"], wt, nt,
                     f"worst (sample {worst.index})")
    return summary


def main(argv=None) -> int:
    """Console entry point; exit status 0 on success, 2 on a bad campaign or FMU."""
    args = _parser().parse_args(argv)
    try:
        s = run(args)
    except (CampaignError, FmuError) as e:
        print(f"hyperlpv-campaign: error: {e}", file=sys.stderr)
        return 2
    print(f"{s['mode']}: {s['samples']} samples ({s['failed']} failed) on {s['execution']} "
          f"in {s['wall_seconds']:.2f} s ({s['samples_per_second']:.1f} samples/s)")
    if s["worst_peak_error_rad"] is not None:
        print(f"worst peak |alpha - alpha_desired| = {s['worst_peak_error_rad']:.6g} rad at "
              f"sample {s['worst_sample']}: " + ", ".join(
                  f"{k} = {v:.6g}" for k, v in s["worst_parameters"].items()))
    pb = s["bounds"]["physical_loop_bound"]
    if pb["value"] is None:
        print(f"physical-loop L2 bound: none ({pb['reason']}); gamma_certified = "
              f"{s['gamma_certified']} is the w -> z gain of the synthesis model, not compared")
    else:
        print(f"physical-loop L2 bound {pb['value']:.6g} ({pb['applies_to']}): measured max "
              f"{pb['measured_max_l2_gain']}, exceeded: {pb['exceeded']}")
    print(f"wrote {Path(args.out) / 'results.csv'} and summary.json")
    return 0


if __name__ == "__main__":
    sys.exit(main())
