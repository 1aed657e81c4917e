"""Campaign runner tests (issue 16, docs/campaign.md): a 200-sample Monte Carlo campaign on a
2-worker LocalCluster, bit-identical to 1 worker with other batches and to the serial run; the
table's columns; the bound comparison; the ctypes batch path against FMPy's FMU2Slave (an
independent host); the worst-case search; an existing scheduler given by address.

The FMU is $HYPERLPV_FMU, else target/fmu/HypersonicLPV.fmu (scripts/test.sh builds it before
pytest), else built here with `hyperlpv fmu --controller $HYPERLPV_CONTROLLER`.
"""

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("distributed")
from hyperlpv_campaign import bounds, cli, config, metrics, output, runner, sampling  # noqa: E402
from hyperlpv_campaign.fmu import OUTPUTS, FmuCache, fmu_sha256  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
CLI = ROOT / ".venv" / "bin" / "hyperlpv-campaign"


@pytest.fixture(scope="session")
def fmu_path():
    env = os.environ.get("HYPERLPV_FMU")
    if env:
        return Path(env)
    p = ROOT / "target" / "fmu" / "HypersonicLPV.fmu"
    if not p.exists():
        args = ["cargo", "run", "--release", "--", "fmu"]
        if os.environ.get("HYPERLPV_CONTROLLER"):
            args += ["--controller", os.environ["HYPERLPV_CONTROLLER"]]
        r = subprocess.run(args, cwd=ROOT, capture_output=True, text=True)
        if r.returncode != 0 or not p.exists():
            pytest.skip("cannot build the FMU:\n" + r.stderr[-2000:])
    return p


def campaign_text(fmu_rel, samples=200, step=0.01, extra="", deltas=None, temperature=None):
    deltas = deltas or """
delta_damping = { distribution = "uniform", low = -1.0, high = 1.0 }
delta_frequency = { distribution = "uniform", low = -1.0, high = 1.0 }
delta_mode_shape = { distribution = "uniform", low = -1.0, high = 1.0 }
"""
    temperature = temperature or """
kind = "ramp"
start_degF = [0.0, 1000.0]
rate_degF_per_s = [100.0, 400.0]
"""
    return f"""fmu = "{fmu_rel}"
samples = {samples}
seed = 7
communication_step_s = {step}
stop_time_s = 10.0
{extra}
[deltas]
{deltas}
[temperature]
{temperature}
[elevon_cmd]
kind = "step"
amplitude_rad = 0.1

[worst_case]
maxiter = 2
popsize = 2
"""


@pytest.fixture
def write_campaign(tmp_path, fmu_path):
    """Write a campaign file in a sub-directory of tmp_path with the FMU path relative to it
    (paths in a campaign file are relative to the file)."""
    def write(name="c.toml", **kw):
        d = tmp_path / "campaigns"
        d.mkdir(exist_ok=True)
        p = d / name
        p.write_text(campaign_text(os.path.relpath(fmu_path, d), **kw))
        return p
    return write


def run_cli(*args):
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1")
    r = subprocess.run([str(CLI), *map(str, args)], capture_output=True, text=True, env=env,
                       timeout=600)
    assert r.returncode == 0, r.stdout + r.stderr
    return r


@pytest.fixture(scope="module")
def mc200(tmp_path_factory, fmu_path):
    """The 200-sample campaign on a 2-worker LocalCluster (default batching), and the same
    on 1 worker with batches of 7 samples, and serially in one batch."""
    d = tmp_path_factory.mktemp("mc")
    c = d / "c.toml"
    c.write_text(campaign_text(os.path.relpath(fmu_path, d)))
    outs = {}
    for name, opts in (("w2", ["--workers", 2]), ("w1", ["--workers", 1, "--batch-size", 7]),
                       ("serial", ["--serial", "--batch-size", 200])):
        outs[name] = d / name
        r = run_cli(c, "--out", outs[name], *opts)
        outs[name + "_stdout"] = r.stdout
    return c, outs


def test_bit_identical_whatever_workers_and_batches(mc200):
    _, outs = mc200
    b2 = (outs["w2"] / "results.csv").read_bytes()
    assert b2 == (outs["w1"] / "results.csv").read_bytes()
    assert b2 == (outs["serial"] / "results.csv").read_bytes()
    s2 = json.loads((outs["w2"] / "summary.json").read_text())
    s1 = json.loads((outs["w1"] / "summary.json").read_text())
    assert s2["workers"] == 2 and s1["workers"] == 1
    assert s1["batch_size"] == 7 and s2["batch_size"] != 7
    for k in ("worst_peak_error_rad", "worst_parameters", "max_l2_gain", "nominal"):
        assert s1[k] == s2[k]


def test_table_columns_and_summary(mc200):
    c, outs = mc200
    rows = output.read_rows(outs["w2"] / "results.csv")
    assert len(rows) == 200
    assert list(rows[0]) == list(output.COLUMNS)
    assert [r["sample"] for r in rows] == list(range(200))
    assert all(r["status"] == "ok" for r in rows)
    for r in rows:
        for k in config.DELTAS:
            assert -1 <= r[k] <= 1
        assert 0 <= r["temperature_start_degF"] <= 1000
        assert 100 <= r["temperature_rate_degF_per_s"] <= 400
        # the L2 gain of a constant 0.1 rad command over n steps is RMS / 0.1
        assert r["l2_gain"] == pytest.approx(r["rms_error_rad"] / 0.1, rel=1e-12)
        assert 0 < r["rms_error_rad"] <= r["peak_error_rad"]
        assert r["peak_elevon_rad"] >= 0.1 - r["peak_controller_cmd_rad"]
    # the parameters are spread over their ranges (200 uniform draws)
    dd = np.array([r["delta_damping"] for r in rows])
    assert dd.min() < -0.9 and dd.max() > 0.9
    s = json.loads((outs["w2"] / "summary.json").read_text())
    for k in ("samples", "failed", "worst_peak_error_rad", "worst_parameters",
              "gamma_certified", "gamma_robust", "samples_per_second"):
        assert k in s
    assert s["samples"] == 200 and s["failed"] == 0
    peaks = [r["peak_error_rad"] for r in rows]
    assert s["worst_peak_error_rad"] == max(peaks)
    assert s["worst_sample"] == int(np.argmax(peaks))
    assert s["samples_per_second"] > 0
    assert (outs["w2"] / "figure.png").stat().st_size > 10_000
    # the same parameters come from the library's generator (drawn on the client)
    camp = config.load(c)
    p = sampling.draw(camp, 200)
    assert np.array_equal(p[:, 0], dd)
    # the first N samples do not depend on the sample count
    assert np.array_equal(sampling.draw(camp, 50), p[:50])


def test_bounds_in_the_summary_apply_only_where_they_should(mc200, fmu_path):
    _, outs = mc200
    s = json.loads((outs["w2"] / "summary.json").read_text())
    cf = bounds.controller_file(fmu_path.read_bytes())
    assert s["gamma_certified"] == bounds.gamma_certified(cf)
    assert s["gamma_certified"] is not None or "certificates" not in cf
    gc = s["bounds"]["gamma_certified"]
    assert "not compared" in gc["applies_to"] and "w -> z" in gc["operator"]
    if cf.get("gamma_robust") is None:
        assert s["gamma_robust"] is None
        assert s["bounds"]["gamma_robust"]["experiment"] == \
            "not applicable: no gamma_robust in this controller file"
    pb = s["bounds"]["physical_loop_bound"]
    expected = bounds.physical_loop_bound(cf)
    assert pb["value"] == expected["value"]
    if cf.get("certificates", {}).get("physical_loop", {}).get("loop_name") == \
            "fmu_physical_loop_uncertain":
        # the synthesized controller carries the 16-vertex certificate: every sample is compared
        assert pb["value"] is not None and pb["delta_range"] == "box", pb
    if pb["value"] is None:
        assert pb["reason"] and "no experiment" in pb["applies_to"]
    else:
        # a measured gain above a bound that applies is a bug, not a result
        assert pb["exceeded"] is False, pb


def _rows(gains, nominal_gain):
    mk = lambda i, g: runner.Row(i, (0.0,) * 5, True, "", (0.0, 0.0, g, 0.0, 0.0))  # noqa: E731
    return [mk(i, g) for i, g in enumerate(gains)], mk(-1, nominal_gain)


def test_bound_comparison_logic():
    gi = metrics.METRICS.index("l2_gain")
    rows, nom = _rows([0.1, 0.5, 0.3], 0.2)
    none = bounds.compare({"gamma_certified": 12.0}, rows, nom, gi)
    assert none["physical_loop_bound"]["value"] is None
    assert "no certificates.physical_loop" in none["physical_loop_bound"]["reason"]
    assert none["gamma_robust"]["value"] is None
    box = {"gamma_certified": 12.0, "certificates": {"physical_loop": {
        "claim": {"kind": "bounded_real", "gamma": 0.4, "delta_range": "box"}}}}
    b = bounds.compare(box, rows, nom, gi)["physical_loop_bound"]
    assert b["measured_max_l2_gain"] == 0.5 and b["exceeded"] is True
    assert b["exceeding_samples"] == [1] and b["ratio_measured_over_bound"] == pytest.approx(1.25)
    nominal_only = json.loads(json.dumps(box))
    nominal_only["certificates"]["physical_loop"]["claim"]["delta_range"] = "nominal"
    b = bounds.compare(nominal_only, rows, nom, gi)["physical_loop_bound"]
    assert b["measured_max_l2_gain"] == 0.2 and b["exceeded"] is False
    assert "nominal run only" in b["applies_to"]
    other = {"certificates": {"physical_loop": {"claim": {"kind": "quadratic_stability"}}}}
    assert "not \"bounded_real\"" in bounds.physical_loop_bound(other)["reason"]


def test_ctypes_batch_path_matches_fmpy(fmu_path, tmp_path):
    """The C stepping loop and the Python ctypes loop against FMPy's FMU2Slave wrappers (a
    second host of the same FMU): the same outputs bit for bit, and the metrics recomputed by
    hand."""
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave
    camp = config.load(_write(tmp_path, fmu_path, step=0.01))
    p = (0.3, -0.7, 0.9, 250.0, 300.0)
    inputs = camp.scenario.inputs(p[3], p[4])
    data = fmu_path.read_bytes()
    cache = FmuCache(str(tmp_path / "cache"))
    loaded = cache.get(fmu_sha256(data), data)
    assert loaded.native, "the C stepping loop was not built by the package install"
    ours = loaded.simulate(p[:3], inputs)  # the C loop
    again = cache.get(fmu_sha256(data), data).simulate(p[:3], inputs)  # after fmi2Reset
    python_loop = loaded.simulate(p[:3], inputs, native=False)
    assert cache.loads == 1
    cache.close()
    assert np.array_equal(ours, again)
    assert np.array_equal(ours, python_loop)

    md = read_model_description(str(fmu_path))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    s = FMU2Slave(guid=md.guid, unzipDirectory=extract(str(fmu_path), str(tmp_path / "x")),
                  modelIdentifier=md.coSimulation.modelIdentifier, instanceName="ref")
    s.instantiate()
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    s.setReal([vr[n] for n in config.DELTAS], list(p[:3]))
    s.exitInitializationMode()
    h = camp.scenario.step_s
    ref = np.empty_like(ours)
    for k in range(camp.scenario.n_steps):
        s.setReal([vr["temperature"], vr["elevon_cmd"]],
                  [inputs.temperature[k], inputs.elevon_cmd[k]])
        s.doStep(currentCommunicationPoint=k * h, communicationStepSize=h)
        ref[k] = s.getReal([vr[n] for n in OUTPUTS])
    s.terminate()
    s.freeInstance()
    assert np.array_equal(ours, ref)
    e = ref[:, 0] - ref[:, 1]
    m = metrics.compute(ours, inputs.elevon_cmd)
    assert m[0] == np.max(np.abs(e))
    assert m[1] == pytest.approx(math.sqrt(np.mean(e ** 2)), rel=1e-14)
    # L2 gain by trapezoidal integrals on the fine grid vs the rectangle rule: close
    t = np.arange(1, len(e) + 1) * h
    trap = math.sqrt(np.trapezoid(e ** 2, t) / np.trapezoid(inputs.elevon_cmd ** 2, t))
    assert m[2] == pytest.approx(trap, rel=2e-2)


def _write(tmp_path, fmu_path, **kw):
    p = tmp_path / "c.toml"
    p.write_text(campaign_text(os.path.relpath(fmu_path, tmp_path), **kw))
    return p


def test_worst_case_serial_finds_the_best_evaluation(tmp_path, fmu_path):
    c = _write(tmp_path, fmu_path)
    out = tmp_path / "wc"
    assert cli.main([str(c), "--worst-case", "--serial", "--out", str(out), "--no-figure"]) == 0
    s = json.loads((out / "summary.json").read_text())
    rows = output.read_rows(out / "results.csv")
    # differential evolution, maxiter 2, popsize 2 x 5 free parameters: 3 generations of 10
    assert s["worst_case"]["nfev"] == len(rows) == 30
    assert s["worst_case"]["peak_error_rad"] == max(r["peak_error_rad"] for r in rows)
    assert s["worst_peak_error_rad"] == s["worst_case"]["peak_error_rad"]
    x = s["worst_case"]["x"]
    assert all(-1 <= x[k] <= 1 for k in config.DELTAS)


def test_existing_scheduler_by_address(tmp_path, fmu_path):
    """A scheduler started here; the CLI in a subprocess connects to its address and gives the
    same table as the serial run; each worker unpacked the FMU from the bytes it received,
    once, in its own directory; the worst-case search on the cluster equals the serial one."""
    from distributed import Client, LocalCluster
    c = _write(tmp_path, fmu_path, samples=40)
    serial = tmp_path / "serial"
    assert cli.main([str(c), "--serial", "--out", str(serial), "--no-figure"]) == 0
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                      dashboard_address=None) as cluster, Client(cluster) as client:
        remote = tmp_path / "remote"
        r = run_cli(c, "--scheduler", cluster.scheduler_address, "--out", remote,
                    "--batch-size", 3, "--no-figure")
        assert cluster.scheduler_address in r.stdout
        assert (remote / "results.csv").read_bytes() == (serial / "results.csv").read_bytes()
        s = json.loads((remote / "summary.json").read_text())
        assert s["execution"] == cluster.scheduler_address and s["workers"] == 2

        def loads(dask_worker):
            cache = dask_worker.plugins[runner.PLUGIN_NAME].cache
            files = [str(p) for p in Path(dask_worker.local_directory).rglob("model.fmu")]
            return cache.loads, files, dask_worker.local_directory
        per_worker = client.run(loads)
        assert sum(v[0] for v in per_worker.values()) >= 1
        for n_loads, files, local in per_worker.values():
            assert n_loads <= 1  # once per worker (one thread), not once per sample
            assert all(f.startswith(local) for f in files) and len(files) == n_loads

        wc_remote = tmp_path / "wc_remote"
        run_cli(c, "--scheduler", cluster.scheduler_address, "--worst-case", "--out",
                wc_remote, "--no-figure")
    wc_serial = tmp_path / "wc_serial"
    assert cli.main([str(c), "--worst-case", "--serial", "--out", str(wc_serial),
                     "--no-figure"]) == 0
    assert (wc_remote / "results.csv").read_bytes() == (wc_serial / "results.csv").read_bytes()


if __name__ == "__main__":
    sys.exit(pytest.main([__file__, "-q"]))
