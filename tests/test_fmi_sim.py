"""A second, independent host (issue 6, item 7): `fmi-sim` (crates.io, v0.7.0, a pure Rust FMI
importer; installed by scripts/setup.sh into target/tools/bin) runs HypersonicLPV.fmu on the
Fig. 9 scenario and its output trajectory is compared with FMPy's, every output at every
communication point, to 1e-9.

Inputs. fmi-sim reads the inputs from a CSV file and, for continuous inputs, interpolates them
LINEARLY between the CSV rows at each communication point t_k = t0 + k h, then records the
outputs, sets the inputs and calls fmi2DoStep(t_k, h); FMPy's FMU2Slave is driven here with
the inputs held over each step. The two agree exactly when the inputs are jump-free and linear
between CSV rows: the temperature ramp 0 -> 5000 degF over 10 s is one segment (time 0 and 10),
and the 0.1 rad elevon step is taken at t = 0 (a constant column, so no jump inside the run).
The FMPy side evaluates the ramp with fmi-sim's own interpolation formula
(T = T0 + ((t - 0) / (10 - 0)) (T1 - T0), t = 0 + k h), so both hosts hand the FMU the same
doubles. A step inside the run would not be comparable this way (fmi-sim would interpolate
the jump over one CSV interval while FMPy holds it).

Skipped (saying so) only when fmi-sim is not installed and CI is not set; under CI=true a
missing fmi-sim is a failure.
"""

import os
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

fmpy = pytest.importorskip("fmpy")
from fmpy import extract, read_model_description  # noqa: E402
from fmpy.fmi2 import FMU2Slave  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
OUTPUTS = ["alpha", "alpha_desired", "alpha_measured", "elevon", "controller_cmd",
           "mode_frequency", "mode_damping", "pitch_rate", "pitch_angle", "velocity", "altitude"]
T_END, T_HOT, ELEVON = 10.0, 5000.0, 0.1
TOL = 1e-9


def fmi_sim():
    env = os.environ.get("HYPERLPV_FMI_SIM")
    cands = [Path(env)] if env else []
    cands.append(ROOT / "target" / "tools" / "bin" / "fmi-sim")
    which = shutil.which("fmi-sim")
    if which:
        cands.append(Path(which))
    for c in cands:
        if c.is_file() and os.access(c, os.X_OK):
            return c
    msg = ("fmi-sim not installed (scripts/setup.sh installs it into target/tools/bin; "
           "or set HYPERLPV_FMI_SIM)")
    if os.environ.get("CI"):
        pytest.fail(msg + " -- required under CI")
    pytest.skip(msg)


@pytest.fixture(scope="module")
def fmu():
    env = os.environ.get("HYPERLPV_FMU")
    p = Path(env) if env else ROOT / "target" / "fmu" / "HypersonicLPV.fmu"
    if not p.exists():
        if os.environ.get("CI"):
            pytest.fail(f"{p} missing (scripts/test.sh builds it before pytest)")
        pytest.skip(f"{p} missing: run `hyperlpv fmu` first (or set HYPERLPV_FMU)")
    return p


def run_fmi_sim(fmu, h, tmp_path):
    exe = fmi_sim()
    inp = tmp_path / "inputs.csv"
    inp.write_text(f"time,temperature,elevon_cmd\n0,0,{ELEVON!r}\n{T_END!r},{T_HOT!r},{ELEVON!r}\n")
    out = tmp_path / "outputs.csv"
    r = subprocess.run([str(exe), "--model", str(fmu), "-i", str(inp), "-o", str(out),
                        "co-simulation", "-s", "0", "-f", repr(T_END), "--output-interval",
                        repr(h), "-n", "0"], capture_output=True, text=True)
    assert r.returncode == 0, f"fmi-sim failed ({r.returncode}):\n{r.stdout[-2000:]}\n{r.stderr[-2000:]}"
    header = out.read_text().splitlines()[0].split(",")
    data = np.loadtxt(out, delimiter=",", skiprows=1, ndmin=2)
    assert header[0] == "time" and set(OUTPUTS) <= set(header), header
    return data[:, 0], {name: data[:, header.index(name)] for name in OUTPUTS}


def run_fmpy(fmu, h, n, tmp_path):
    md = read_model_description(str(fmu))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    d = extract(str(fmu), unzipdir=str(tmp_path / "unzipped"))
    s = FMU2Slave(guid=md.guid, unzipDirectory=d,
                  modelIdentifier=md.coSimulation.modelIdentifier, instanceName="fmpy")
    s.instantiate()
    s.setupExperiment(startTime=0.0, stopTime=T_END)
    s.enterInitializationMode()

    def inputs(k):
        t = 0.0 + k * h  # fmi-sim's communication points, from k
        temp = 0.0 + ((t - 0.0) / (T_END - 0.0)) * (T_HOT - 0.0)  # fmi-sim's Linear formula
        s.setReal([vr["temperature"], vr["elevon_cmd"]], [temp, ELEVON])

    inputs(0)
    s.exitInitializationMode()
    out_vrs = [vr[o] for o in OUTPUTS]
    rows = [s.getReal(out_vrs)]
    for k in range(n):
        inputs(k)
        s.doStep(currentCommunicationPoint=0.0 + k * h, communicationStepSize=h)
        rows.append(s.getReal(out_vrs))
    s.terminate()
    s.freeInstance()
    res = np.array(rows)
    return {name: res[:, j] for j, name in enumerate(OUTPUTS)}


@pytest.mark.parametrize("h", [1e-3, 1e-2])
def test_fmi_sim_matches_fmpy_on_fig9(fmu, h, tmp_path):
    t, sim = run_fmi_sim(fmu, h, tmp_path)
    n = int(round(T_END / h))
    assert len(t) == n + 1, f"fmi-sim recorded {len(t)} points, expected {n + 1}"
    # fmi-sim computes its communication points from k (t0 + k h): no drift
    assert np.array_equal(t, 0.0 + np.arange(n + 1) * h), "fmi-sim time grid"
    ref = run_fmpy(fmu, h, n, tmp_path)
    worst, lines = 0.0, []
    for name in OUTPUTS:
        a, b = sim[name], ref[name]
        assert np.all(np.isfinite(a)), name
        diff = np.abs(a - b)
        scale = max(1.0, float(np.max(np.abs(b))))
        worst = max(worst, float(diff.max()) / scale)
        lines.append(f"{name}: max |fmi-sim - FMPy| = {diff.max():.3e} (max |y| {np.max(np.abs(b)):.4g})")
        assert diff.max() <= TOL * scale, (
            f"{name}: fmi-sim and FMPy differ by {diff.max():e} at t = {t[int(diff.argmax())]}")
    # a real trajectory (not all zeros): the scheduled loop responds to the elevon step
    assert np.max(np.abs(ref["alpha"])) > 1e-3 and abs(ref["altitude"][-1]) > 1.0
    print(f"h = {h}: {n} steps, max scaled difference {worst:.3e}\n  " + "\n  ".join(lines))
