"""Running samples: serially in this process, or as Dask tasks on a LocalCluster or an
existing scheduler (docs/campaign.md §3-§5).

The client reads the FMU once and sends its bytes to the workers (`Client.scatter` with
broadcast, one copy per worker); a task receives the bytes and their SHA-256, and the worker's
`FmuCachePlugin` unpacks and instantiates the FMU the first time it sees that hash. Workers
never read the client's file system. Rows come back in sample order whatever the batching,
and every sample's parameters were drawn on the client beforehand (`sampling.draw`), so the
table is bit-identical for any number of workers or batch size.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from . import metrics
from .config import PARAMETERS, Campaign
from .fmu import FmuCache, SampleRefused
from .scenario import Scenario

PLUGIN_NAME = "hyperlpv-fmu-cache"


@dataclass
class Row:
    """One sample's result: parameters, status, FMU message (failed rows), metrics."""

    index: int
    parameters: tuple
    ok: bool
    message: str
    values: tuple


def run_batch(fmu_bytes: bytes, digest: str, scenario: Scenario, indices, parameters,
              cache: FmuCache | None = None) -> list:
    """Simulate a batch of samples with one FMU instance (per worker thread); a sample the
    FMU refuses is a failed row carrying the FMU's message, and the batch goes on."""
    if cache is None:
        from distributed import get_worker
        cache = get_worker().plugins[PLUGIN_NAME].cache
    fmu = cache.get(digest, fmu_bytes)
    d = scenario.elevon_cmd()
    rows = []
    for i, p in zip(indices, parameters):
        p = tuple(float(x) for x in p)
        inputs = scenario.inputs(p[3], p[4], d)
        try:
            out = fmu.simulate(p[:3], inputs)
        except SampleRefused as e:
            rows.append(Row(int(i), p, False, str(e), (math.nan,) * len(metrics.METRICS)))
            continue
        rows.append(Row(int(i), p, True, "", metrics.compute(out, d)))
    return rows


def trajectory(fmu_bytes: bytes, digest: str, scenario: Scenario, parameters,
               cache: FmuCache) -> np.ndarray:
    """Times and tracking error e(t_1..t_n) of one sample (for the figure)."""
    fmu = cache.get(digest, fmu_bytes)
    p = tuple(float(x) for x in parameters)
    out = fmu.simulate(p[:3], scenario.inputs(p[3], p[4]))
    t = (np.arange(scenario.n_steps) + 1) * scenario.step_s
    return np.column_stack([t, metrics.tracking_error(out)])


def _plugin_base():
    from distributed import WorkerPlugin
    return WorkerPlugin


class FmuCachePlugin(_plugin_base()):
    """Dask worker plugin holding the worker's FmuCache (one per worker process; the FMU is
    unpacked in the worker's own local directory)."""

    name = PLUGIN_NAME

    def __init__(self):
        super().__init__()
        self.cache = None

    def setup(self, worker):
        """Called by the worker when the plugin is registered."""
        self.cache = FmuCache(worker.local_directory)

    def teardown(self, worker):
        """Called when the worker closes."""
        if self.cache is not None:
            self.cache.close()


def local_cluster(workers: int):
    """A LocalCluster of `workers` single-threaded worker processes, without the dashboard
    and without the workers' statistical profiler: the profiler samples every thread's stack
    every 10 ms under the GIL, which measured about +70% CPU per sample on this stepping
    loop (docs/campaign.md §9). Workers of an existing cluster are configured by whoever
    starts them (DASK_DISTRIBUTED__WORKER__PROFILE__ENABLED=False)."""
    import dask
    from distributed import LocalCluster
    with dask.config.set({"distributed.worker.profile.enabled": False}):
        return LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                            dashboard_address=None)


def batches(n: int, batch_size: int):
    """Index ranges [start, stop) of the batches."""
    return [(s, min(n, s + batch_size)) for s in range(0, n, batch_size)]


def default_batch_size(n: int, workers: int) -> int:
    """About four batches per worker (load balance against per-task overhead), at most 250
    samples per batch."""
    return max(1, min(250, math.ceil(n / (4 * max(1, workers)))))


class Executor:
    """Runs batches serially (no Dask) or on a Dask client; `map_batches` returns the rows in
    sample order."""

    def __init__(self, fmu_bytes: bytes, digest: str, client=None, progress=False):
        self.fmu_bytes, self.digest, self.client, self.progress = fmu_bytes, digest, client, progress
        self.local_cache = FmuCache() if client is None else None
        self._remote_bytes = None
        if client is not None:
            client.register_plugin(FmuCachePlugin(), name=PLUGIN_NAME)
            [self._remote_bytes] = client.scatter([fmu_bytes], broadcast=True, hash=False)

    @property
    def workers(self) -> int:
        """Number of workers (1 when serial)."""
        if self.client is None:
            return 1
        return max(1, len(self.client.scheduler_info()["workers"]))

    def map_batches(self, scenario: Scenario, parameters: np.ndarray, batch_size: int) -> list:
        """All rows for `parameters` (one row per line), in order."""
        spans = batches(len(parameters), batch_size)
        if self.client is None:
            rows = []
            for s, e in spans:
                rows += run_batch(self.fmu_bytes, self.digest, scenario, range(s, e),
                                  parameters[s:e], cache=self.local_cache)
            return rows
        futures = [self.client.submit(run_batch, self._remote_bytes, self.digest, scenario,
                                      list(range(s, e)), parameters[s:e], pure=False)
                   for s, e in spans]
        if self.progress:
            from distributed import progress
            progress(futures)
        rows = []
        for f in futures:  # in submission order = sample order
            rows += f.result()
        return rows

    def close(self):
        """Free the local FMU instances."""
        if self.local_cache is not None:
            self.local_cache.close()


@dataclass
class CampaignResult:
    """Rows of a Monte Carlo run, the nominal row, and the time it took."""

    rows: list
    nominal: Row
    wall_s: float
    workers: int
    batch_size: int


def monte_carlo(campaign: Campaign, executor: Executor, parameters: np.ndarray,
                nominal: np.ndarray, batch_size: int | None = None) -> CampaignResult:
    """Run every sample (and, outside the timing, the nominal sample)."""
    bs = batch_size or default_batch_size(len(parameters), executor.workers)
    t0 = time.perf_counter()
    rows = executor.map_batches(campaign.scenario, parameters, bs)
    wall = time.perf_counter() - t0
    [nom] = executor.map_batches(campaign.scenario, nominal[None, :], 1)
    nom.index = -1  # not a Monte Carlo sample
    return CampaignResult(rows, nom, wall, executor.workers, bs)


@dataclass
class WorstCaseResult:
    """Outcome of the worst-case search."""

    x: np.ndarray
    peak_error_rad: float
    nfev: int
    nit: int
    message: str
    evaluations: list
    wall_s: float


def worst_case(campaign: Campaign, executor: Executor) -> WorstCaseResult:
    """Maximise peak |alpha - alpha_desired| over the deltas and the temperature-ramp
    parameters with SciPy's differential evolution (Storn and Price 1997), seeded, with
    `updating="deferred"` so each generation is one map: every generation's population is
    evaluated as Dask tasks (docs/campaign.md §5). Fixed parameters stay fixed. A sample the
    FMU refuses scores 0 (no error measured) and is kept among the evaluations."""
    from scipy.optimize import differential_evolution

    wc = campaign.worst_case
    free = [n for n in PARAMETERS if campaign.distributions[n].kind != "fixed"]
    base = np.array([campaign.distributions[n].low for n in PARAMETERS])
    idx = [PARAMETERS.index(n) for n in free]
    bounds = [(campaign.distributions[n].low, campaign.distributions[n].high) for n in free]
    evaluations: list = []

    def full(x):
        p = base.copy()
        p[idx] = x
        return p

    def objective(x):  # only used when nothing is free (no map)
        raise AssertionError("evaluated through the map")

    def dask_map(_func, population):
        pop = np.array([full(x) for x in population])
        bs = default_batch_size(len(pop), executor.workers)
        rows = executor.map_batches(campaign.scenario, pop, bs)
        for r in rows:
            r.index = len(evaluations)
            evaluations.append(r)
        return [-r.values[0] if r.ok else 0.0 for r in rows]

    t0 = time.perf_counter()
    if not free:
        rows = executor.map_batches(campaign.scenario, base[None, :], 1)
        evaluations += rows
        r = rows[0]
        return WorstCaseResult(base, r.values[0], 1, 0, "no free parameter: one evaluation",
                               evaluations, time.perf_counter() - t0)
    res = differential_evolution(objective, bounds, maxiter=wc.maxiter, popsize=wc.popsize,
                                 rng=np.random.default_rng(wc.seed), polish=False, tol=0.0,
                                 updating="deferred", workers=dask_map)
    return WorstCaseResult(full(res.x), -float(res.fun), int(res.nfev), int(res.nit),
                           str(res.message), evaluations, time.perf_counter() - t0)
