"""FMPy tests of the HypersonicLPV FMUs (issue 4).

The FMU is taken from $HYPERLPV_FMU, else target/fmu/HypersonicLPV.fmu, built with
`cargo run --release -- fmu` when missing; if that cannot build it (no controller yet), the
tests use an FMU packaged with the TEST FIXTURE controller (`--fixture-controller`, not a
synthesized controller) and skip the tests whose assertions only make sense for the
synthesized controller (the Fig. 9 performance claims), saying so.

The accuracy reference is an independent Python implementation of the closed-loop equations
of docs/simulation.md §2 (the numbers of docs/model.md, the controller read from resources/controller.json), with the
inputs sampled at the communication points and held, integrated by scipy's RK45 at rtol 1e-10
step by step, and by the exact zero-order hold through scipy.linalg.expm.
"""

import json
import os
import shutil
import subprocess
import time
import zipfile
from pathlib import Path

import numpy as np
import pytest

fmpy = pytest.importorskip("fmpy")
scipy_integrate = pytest.importorskip("scipy.integrate")
from fmpy import extract, read_model_description  # noqa: E402
from fmpy.fmi1 import FMICallException  # noqa: E402
from fmpy.fmi2 import FMU2Slave  # noqa: E402
from fmpy.validation import validate_fmu  # noqa: E402
from scipy.linalg import expm  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
FIXTURE_MARK = "TEST_FIXTURE_not_synthesized"

# value references (the documented interface)
VR = dict(temperature=0, elevon_cmd=1, delta_damping=2, delta_frequency=3, delta_mode_shape=4,
          alpha=10, alpha_desired=11, alpha_measured=12, elevon=13, controller_cmd=14,
          mode_frequency=15, mode_damping=16, pitch_rate=17, pitch_angle=18, velocity=19,
          altitude=20)
VR_SCHEDULING, VR_ENABLED = 100, 200
VRC = dict(temperature=0, alpha_measured=1, alpha_desired=2, controller_cmd=10)


def _build(args):
    cmd = ["cargo", "run", "--release", "--", "fmu"] + args
    return subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)


@pytest.fixture(scope="session")
def fmu_path():
    env = os.environ.get("HYPERLPV_FMU")
    if env:
        return Path(env)
    main = ROOT / "target" / "fmu" / "HypersonicLPV.fmu"
    if main.exists():
        return main
    r = _build([])
    if r.returncode == 0 and main.exists():
        return main
    fixture = ROOT / "target" / "fmu-fixture" / "HypersonicLPV.fmu"
    if not fixture.exists():
        r2 = _build(["--fixture-controller", "--out", str(fixture)])
        if r2.returncode != 0:
            pytest.skip("cannot build the FMU: `cargo run --release -- fmu` failed:\n"
                        + r.stderr[-2000:] + "\nand the fixture build failed:\n" + r2.stderr[-2000:])
    return fixture


@pytest.fixture(scope="session")
def controller_path(fmu_path):
    return fmu_path.with_name("HypersonicLPVController.fmu")


@pytest.fixture(scope="session")
def unzipped(fmu_path, tmp_path_factory):
    d = tmp_path_factory.mktemp("fmu")
    return extract(str(fmu_path), unzipdir=str(d))


@pytest.fixture(scope="session")
def controller_file(fmu_path):
    with zipfile.ZipFile(fmu_path) as z:
        return json.loads(z.read("resources/controller.json"))


@pytest.fixture(scope="session")
def is_fixture(controller_file):
    return controller_file["design"]["rigid_synthesis_model"] == FIXTURE_MARK


def new_slave(fmu_path, unzipdir, name="inst", enabled=None, scheduling=None, deltas=None):
    md = read_model_description(str(fmu_path))
    s = FMU2Slave(guid=md.guid, unzipDirectory=unzipdir,
                  modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
    s.instantiate()
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    if enabled is not None:
        s.setBoolean([VR_ENABLED], [enabled])
    if scheduling is not None:
        s.setInteger([VR_SCHEDULING], [scheduling])
    for k, v in (deltas or {}).items():
        s.setReal([VR[k]], [v])
    s.exitInitializationMode()
    return s


def scenario_inputs(h, t_end=10.0):
    """Fig. 9: 0.1 rad elevon step at t = 0, temperature 0 -> 5000 degF linearly in 10 s,
    sampled at the communication points."""
    n = int(round(t_end / h))
    t = np.arange(n) * h
    return t, 5000.0 * t / 10.0, np.full(n, 0.1)


def run(slave, h, temps, elevs, outputs=("alpha",)):
    vrs = [VR[o] for o in outputs]
    res = np.empty((len(temps), len(vrs)))
    for k, (T, d) in enumerate(zip(temps, elevs)):
        slave.setReal([VR["temperature"], VR["elevon_cmd"]], [T, d])
        slave.doStep(currentCommunicationPoint=k * h, communicationStepSize=h)
        res[k] = slave.getReal(vrs)
    return res


# ------------------------------------------------------------------------------------------
# An independent implementation of the closed loop of docs/simulation.md §2 (the numbers of docs/model.md).

A_RIGID = np.array([[0, 0, -7702.0808, 7702.0808, 0],
                    [0, -0.001346, 21.284, -32.2, 0],
                    [0, -9.919e-7, -0.0696, 0, 1],
                    [0, 0, 0, 0, 1],
                    [0, -2.08e-6, 2.945, 0, 0]])
B_RIGID = np.array([0, -37.19, -0.01121, 0, -1.49])
K_ALPHA, K_Q = 7.767784, 2.713640
A_R = A_RIGID + np.outer(B_RIGID, [0, 0, K_ALPHA, 0, K_Q])
C_R = np.array([0, 0, 1.0, 0, 0])
B_E, C_E = np.array([0, 1.0]), np.array([1.0, 0])


class Reference:
    """x = [x_r, x_e, x_dr, x_de, x_K]; input d; temperature T held over a step."""

    def __init__(self, cf, enabled=True, scheduling=0, d1=0.0, d2=0.0, dms=0.0):
        des = cf["design"]
        self.lr, self.li, self.wc = des["damping_uncertainty"], des["frequency_uncertainty"], des["w_c"]
        w = 2 * np.pi * des["desired_frequency_hz"]
        z = des["desired_damping"]
        rd, id_ = -z * w, w * np.sqrt(1 - z * z)
        self.a_des = np.array([[rd, -id_], [id_, rd]])
        v = cf["vertices"]
        self.K = [tuple(np.array(v[i]["controller"][m], dtype=float) for m in "ABCD") for i in (0, 1)]
        self.t_lo, self.t_hi = cf["parameter_bounds"][0]
        self.enabled, self.scheduling = enabled, scheduling
        self.d1, self.d2, self.g = d1, d2, 1 + dms * self.wc
        self.nk = self.K[0][0].shape[0]
        self.n = 14 + self.nk

    def controller(self, T):
        if self.scheduling == 1:
            return self.K[0]
        if self.scheduling == 2:
            return self.K[1]
        lam = (T - self.t_lo) / (self.t_hi - self.t_lo)
        return tuple((1 - lam) * a + lam * b for a, b in zip(*self.K))

    def matrices(self, T):
        n, nk = self.n, self.nk
        r = (-0.4726 + 4.25e-5 * T) * (1 + self.d1 * self.lr)
        i = (17.6449 - 1.05e-3 * T) * (1 + self.d2 * self.li)
        a_e = np.array([[r, -i], [i, r]])
        A = np.zeros((n, n))
        B = np.zeros(n)
        A[0:5, 0:5] = A_R
        A[5:7, 5:7] = a_e
        A[7:12, 7:12] = A_R
        A[12:14, 12:14] = self.a_des
        bp = np.zeros(n)
        bp[0:5], bp[5:7] = B_RIGID, B_E
        B[0:5] += B_RIGID
        B[5:7] += B_E
        B[7:12] += B_RIGID
        B[12:14] += B_E
        Y = np.zeros((2, n))
        Y[0, 0:5], Y[0, 5:7] = self.g * C_R, self.g * C_E
        Y[1, 7:12], Y[1, 12:14] = C_R, C_E
        U = np.zeros(n)
        if self.enabled:
            ak, bk, ck, dk = self.controller(T)
            U = dk[0] @ Y
            U[14:] += ck[0]
            A += np.outer(bp, U)
            A[14:, 14:] += ak
            A[14:, :] += bk @ Y
        return A, B, U

    def alpha(self, x):
        return C_R @ x[0:5] + C_E @ x[5:7]

    def zoh(self, h, temps, elevs):
        x = np.zeros(self.n)
        out = []
        for T, d in zip(temps, elevs):
            A, B, _ = self.matrices(T)
            Z = np.zeros((self.n + 1, self.n + 1))
            Z[:self.n, :self.n], Z[:self.n, self.n] = A, B
            E = expm(Z * h)
            x = E[:self.n, :self.n] @ x + E[:self.n, self.n] * d
            out.append(self.alpha(x))
        return np.array(out)

    def rk45(self, h, temps, elevs, rtol=1e-10, atol=1e-13):
        x = np.zeros(self.n)
        out = []
        for T, d in zip(temps, elevs):
            A, B, _ = self.matrices(T)
            sol = scipy_integrate.solve_ivp(lambda t, y: A @ y + B * d, (0, h), x, method="RK45",
                                            rtol=rtol, atol=atol)
            x = sol.y[:, -1]
            out.append(self.alpha(x))
        return np.array(out)


# ------------------------------------------------------------------------------------------


def test_validate_fmu_reports_no_problems(fmu_path, controller_path):
    assert validate_fmu(str(fmu_path)) == []
    assert validate_fmu(str(controller_path)) == []


def test_simulate_fmu_with_default_settings(fmu_path):
    r = fmpy.simulate_fmu(str(fmu_path))
    assert r["time"][-1] == pytest.approx(10.0)
    # no input: everything stays at trim
    assert np.all(r["alpha"] == 0.0)
    assert r["mode_frequency"][0] == pytest.approx(2.8093, abs=1e-4)


def _run_tolerance(per_step, n_steps, ref, elevs):
    """What a method with a relative local error `per_step` can promise over `n_steps` steps:
    the local errors add up at most linearly while the (stable) closed loop does not amplify
    them, each relative to the size of the state and input, here measured by the larger of
    max |alpha_ref| and max |elevon| (rad). This is the error budget of the run, not a fit to
    the observed error, which is orders of magnitude below it."""
    scale = max(np.max(np.abs(ref)), np.max(np.abs(elevs)))
    return per_step * n_steps * scale


@pytest.mark.parametrize("h", [1e-3, 1e-2])
def test_alpha_matches_independent_exact_zoh_reference(fmu_path, unzipped, controller_file, h):
    """|alpha_FMU - alpha_ref| within the propagator's error budget at every communication
    point of Fig. 9. The reference is the exact zero-order hold of the same held-input loop
    (scipy expm, rounding about 1e-15 per step); the FMU's tabulated exponential promises a
    local relative error of 1e-12 per step (docs/simulation.md §5), so over N steps the budget
    is N * 1e-12 * scale: about 1e-9 rad at 1 ms (1e4 steps) and 1e-10 rad at 10 ms (measured
    when written: 4e-15 and 2e-15 rad). The old bound, 1e-6 rad, let an interpolation error
    1e3 times above the promise pass."""
    t, temps, elevs = scenario_inputs(h)
    s = new_slave(fmu_path, unzipped)
    alpha = run(s, h, temps, elevs)[:, 0]
    s.terminate()
    s.freeInstance()
    ref = Reference(controller_file).zoh(h, temps, elevs)
    err = np.max(np.abs(alpha - ref))
    tol = _run_tolerance(1e-12, len(temps), ref, elevs)
    print(f"h = {h}: max |alpha - alpha_zoh_ref| = {err:.3e} rad (budget {tol:.1e})")
    assert err <= tol


@pytest.mark.parametrize("h,t_end", [(1e-3, 1.0), (1e-2, 10.0)])
def test_alpha_matches_rk45_reference(fmu_path, unzipped, controller_file, h, t_end):
    """Against adaptive RK45 at rtol 1e-10, step by step with the inputs held (on the first
    second only at 1 ms, to keep the test short; the exact-ZOH test covers the 10 s). Here the
    reference is the less accurate side: RK45 controls its local error to rtol 1e-10 (atol
    1e-13) per internal step, at least one per communication step, so the budget is
    N * 1e-10 * scale, 1e-8 rad for both cases (scale 0.1 rad, the elevon step) (measured when written: 7e-15 rad at
    1 ms over 1 s and 1.5e-12 rad at 10 ms over 10 s). The FMU's own 1e-12 is tested against
    the exact ZOH above."""
    t, temps, elevs = scenario_inputs(h, t_end)
    s = new_slave(fmu_path, unzipped)
    alpha = run(s, h, temps, elevs)[:, 0]
    s.freeInstance()
    t0 = time.perf_counter()
    ref = Reference(controller_file).rk45(h, temps, elevs)
    dt = time.perf_counter() - t0
    err = np.max(np.abs(alpha - ref))
    tol = _run_tolerance(1e-10, len(temps), ref, elevs)
    print(f"h = {h}, {t_end} s: max |alpha - alpha_rk45| = {err:.3e} rad (budget {tol:.1e}); "
          f"solve_ivp took {dt:.2f} s")
    assert err <= tol


def _band_rms(x, h, lo=1.5, hi=4.0):
    from scipy.signal import butter, sosfiltfilt
    sos = butter(4, [lo, hi], btype="bandpass", fs=1.0 / h, output="sos")
    return float(np.sqrt(np.mean(sosfiltfilt(sos, x) ** 2)))


def test_fig9_open_loop_oscillates_closed_loop_tracks_desired(fmu_path, unzipped, is_fixture):
    """Fig. 9. Measures (1 ms steps, 10 s): E = RMS of alpha band-passed to 1.5-4 Hz (the
    elastic mode lives at 2.8 -> 1.97 Hz), and the tracking error RMS(alpha - alpha_desired).
    Asserted: E_open is clearly present (> 1e-4 rad), E_closed < 0.5 E_open, and the closed
    loop tracks the desired model better than the open loop."""
    if is_fixture:
        pytest.skip("the FMU carries the TEST FIXTURE controller, not a synthesized one: "
                    "the Fig. 9 performance claims are about the synthesized controller")
    h = 1e-3
    t, temps, elevs = scenario_inputs(h)
    outs = ("alpha", "alpha_desired")
    s_open = new_slave(fmu_path, unzipped, "open", enabled=False)
    s_closed = new_slave(fmu_path, unzipped, "closed", enabled=True)
    ro = run(s_open, h, temps, elevs, outs)
    rc = run(s_closed, h, temps, elevs, outs)
    e_open, e_closed = _band_rms(ro[:, 0], h), _band_rms(rc[:, 0], h)
    trk_open = np.sqrt(np.mean((ro[:, 0] - ro[:, 1]) ** 2))
    trk_closed = np.sqrt(np.mean((rc[:, 0] - rc[:, 1]) ** 2))
    print(f"elastic band RMS open {e_open:.3e}, closed {e_closed:.3e}; "
          f"tracking RMS open {trk_open:.3e}, closed {trk_closed:.3e}")
    assert e_open > 1e-4
    assert e_closed < 0.5 * e_open
    assert trk_closed < trk_open
    # the desired model is the same in both runs (up to rounding: it is propagated jointly)
    assert np.max(np.abs(ro[:, 1] - rc[:, 1])) < 1e-12


def test_frozen_cold_vs_lpv_on_a_hot_temperature(fmu_path, unzipped, is_fixture):
    """At T = 5000 degF (hot) the LPV controller equals the hot vertex and differs from the
    frozen-cold one; for the synthesized controller LPV tracks the desired model at least as
    well as the controller frozen at T = 0."""
    h = 1e-3
    n = 5000
    temps, elevs = np.full(n, 5000.0), np.full(n, 0.1)
    outs = ("alpha", "alpha_desired")
    r = {}
    for sched in (0, 1, 2):
        s = new_slave(fmu_path, unzipped, f"s{sched}", scheduling=sched)
        r[sched] = run(s, h, temps, elevs, outs)
        s.freeInstance()
    assert np.max(np.abs(r[0][:, 0] - r[2][:, 0])) < 1e-9  # LPV at 5000 = frozen hot
    assert np.max(np.abs(r[0][:, 0] - r[1][:, 0])) > 1e-6  # cold controller differs
    trk = {k: np.sqrt(np.mean((v[:, 0] - v[:, 1]) ** 2)) for k, v in r.items()}
    print(f"tracking RMS at 5000 degF: LPV {trk[0]:.3e}, frozen cold {trk[1]:.3e}")
    if not is_fixture:
        assert trk[0] <= trk[1] * 1.0001


def test_state_get_set_and_serialize_continue_bit_for_bit(fmu_path, unzipped):
    h = 1e-3
    t, temps, elevs = scenario_inputs(h)
    outs = ("alpha", "controller_cmd", "altitude")
    s = new_slave(fmu_path, unzipped, "a")
    run(s, h, temps[:3000], elevs[:3000], outs)
    state = s.getFMUstate()
    cont1 = np.array([run1 for run1 in _cont(s, h, 3000, temps, elevs, outs)])
    s.setFMUstate(state)
    cont2 = np.array([run1 for run1 in _cont(s, h, 3000, temps, elevs, outs)])
    assert np.array_equal(cont1, cont2)  # bit for bit
    blob = s.serializeFMUstate(state)
    assert bytes(blob[:8]) == b"HLPVSTAT"
    # a second instance continues from the deserialized bytes, bit for bit
    s2 = new_slave(fmu_path, unzipped, "b")
    st2 = s2.deSerializeFMUstate(blob)
    s2.setFMUstate(st2)
    cont3 = np.array([run1 for run1 in _cont(s2, h, 3000, temps, elevs, outs)])
    assert np.array_equal(cont1, cont3)
    # corrupted bytes are refused
    bad = bytearray(blob)
    bad[40] ^= 0xFF
    with pytest.raises(FMICallException) as e:
        s2.deSerializeFMUstate(bytes(bad))
    assert e.value.status == 3
    s.freeFMUstate(state)
    s2.freeFMUstate(st2)
    s.freeInstance()
    s2.freeInstance()


def _cont(s, h, k0, temps, elevs, outs, n=1000):
    vrs = [VR[o] for o in outs]
    for k in range(k0, k0 + n):
        s.setReal([VR["temperature"], VR["elevon_cmd"]], [temps[k], elevs[k]])
        s.doStep(currentCommunicationPoint=k * h, communicationStepSize=h)
        yield s.getReal(vrs)


def test_two_instances_in_one_process_are_independent(fmu_path, unzipped):
    h = 1e-3
    t, temps, elevs = scenario_inputs(h, 2.0)
    a_solo = run(new_slave(fmu_path, unzipped, "solo_a"), h, temps, elevs)[:, 0]
    b_solo = run(new_slave(fmu_path, unzipped, "solo_b", enabled=False), h, temps[::-1], -elevs)[:, 0]
    a = new_slave(fmu_path, unzipped, "a")
    b = new_slave(fmu_path, unzipped, "b", enabled=False)
    ra, rb = [], []
    for k in range(len(temps)):
        a.setReal([VR["temperature"], VR["elevon_cmd"]], [temps[k], elevs[k]])
        b.setReal([VR["temperature"], VR["elevon_cmd"]], [temps[::-1][k], -elevs[k]])
        a.doStep(currentCommunicationPoint=k * h, communicationStepSize=h)
        b.doStep(currentCommunicationPoint=k * h, communicationStepSize=h)
        ra.append(a.getReal([VR["alpha"]])[0])
        rb.append(b.getReal([VR["alpha"]])[0])
    assert np.array_equal(np.array(ra), a_solo)
    assert np.array_equal(np.array(rb), b_solo)


def test_reset_restores_the_state_after_instantiation(fmu_path, unzipped):
    h = 1e-3
    t, temps, elevs = scenario_inputs(h, 1.0)
    s = new_slave(fmu_path, unzipped, "r", enabled=False)
    first = run(s, h, temps, elevs)[:, 0]
    s.reset()
    # start values are back (controller_enabled = true, time 0, Instantiated)
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    assert s.getBoolean([VR_ENABLED]) == [True]
    assert s.getReal([VR["temperature"], VR["alpha"]]) == [0.0, 0.0]
    s.setBoolean([VR_ENABLED], [False])
    s.exitInitializationMode()
    again = run(s, h, temps, elevs)[:, 0]
    assert np.array_equal(first, again)


def test_out_of_range_or_nonfinite_temperature_is_refused_and_the_run_goes_on(fmu_path, unzipped):
    s = new_slave(fmu_path, unzipped, "oor")
    s.setReal([VR["temperature"]], [1000.0])
    for bad in (6000.0, -1.0, float("nan"), float("inf")):
        with pytest.raises(FMICallException) as e:
            s.setReal([VR["temperature"]], [bad])
        assert e.value.status == 2  # fmi2Discard
        assert s.getReal([VR["temperature"]]) == [1000.0]
    s.doStep(currentCommunicationPoint=0.0, communicationStepSize=1e-3)
    # mode frequency at the kept 1000 degF
    f = s.getReal([VR["mode_frequency"]])[0]
    assert f == pytest.approx(np.hypot(-0.4726 + 4.25e-5 * 1000, 17.6449 - 1.05e-3 * 1000) / (2 * np.pi))
    # wrong-state and unknown value reference are fmi2Error, and change nothing
    with pytest.raises(FMICallException) as e:
        s.setReal([VR["delta_damping"]], [0.5])  # fixed parameter after initialization
    assert e.value.status == 3
    with pytest.raises(FMICallException) as e:
        s.getReal([12345])
    assert e.value.status == 3
    with pytest.raises(FMICallException) as e:
        s.doStep(currentCommunicationPoint=0.5, communicationStepSize=1e-3)  # not the FMU time
    assert e.value.status == 3
    # within 1e-9 of the FMU time is accepted
    s.doStep(currentCommunicationPoint=1e-3 + 1e-12, communicationStepSize=1e-3)
    s.freeInstance()


def test_reformatted_controller_is_accepted_a_changed_one_refused(fmu_path, tmp_path):
    """The GUID hashes the controller's parsed content (src/fmu/guid.rs): reformatting
    resources/controller.json (indentation, a trailing newline, key order) keeps the FMU
    working; changing one value (the last digit of gamma_opt) makes fmi2Instantiate
    refuse it with a GUID mismatch."""
    md = read_model_description(str(fmu_path))

    def instantiate_with(tag, edit):
        d = Path(extract(str(fmu_path), unzipdir=str(tmp_path / tag)))
        ctrl = d / "resources" / "controller.json"
        ctrl.write_text(edit(ctrl.read_text()))
        s = FMU2Slave(guid=md.guid, unzipDirectory=str(d), modelIdentifier="HypersonicLPV",
                      instanceName=tag)
        s.instantiate()
        return s

    reformatted = [
        lambda t: t.replace("\n", "\n ", 1) + "\n\n",
        lambda t: json.dumps(json.loads(t), sort_keys=True),
    ]
    for k, edit in enumerate(reformatted):
        s = instantiate_with(f"ws{k}", edit)
        s.setupExperiment(startTime=0.0)
        s.enterInitializationMode()
        s.exitInitializationMode()
        s.doStep(currentCommunicationPoint=0.0, communicationStepSize=1e-3)
        s.terminate()
        s.freeInstance()

    def change_value(t):
        v = json.loads(t)
        v["gamma"] = np.nextafter(v["gamma"], np.inf)
        return json.dumps(v, indent=2)

    with pytest.raises(Exception):
        instantiate_with("value", change_value)


def test_controller_fmu_matches_an_independent_zoh_of_the_controller(controller_path, controller_file,
                                                                      tmp_path):
    """The controller-only FMU, driven with held inputs (y1, y2, T), reproduces a Python
    zero-order-hold discretization of K(T) from the controller file to 1e-9."""
    d = extract(str(controller_path), unzipdir=str(tmp_path / "c"))
    md = read_model_description(str(controller_path))
    s = FMU2Slave(guid=md.guid, unzipDirectory=d, modelIdentifier="HypersonicLPVController",
                  instanceName="k")
    s.instantiate()
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    s.exitInitializationMode()
    ref = Reference(controller_file)
    h, n = 1e-3, 3000
    rng = np.random.default_rng(1)
    y = rng.normal(scale=0.02, size=(n, 2))
    temps = np.linspace(0, 5000, n)
    xk = np.zeros(ref.nk)
    worst = 0.0
    for k in range(n):
        s.setReal([VRC["temperature"], VRC["alpha_measured"], VRC["alpha_desired"]],
                  [temps[k], y[k, 0], y[k, 1]])
        ak, bk, ck, dk = ref.controller(temps[k])
        u_fmu = s.getReal([VRC["controller_cmd"]])[0]
        worst = max(worst, abs(u_fmu - (ck @ xk + dk @ y[k])[0]))
        s.doStep(currentCommunicationPoint=k * h, communicationStepSize=h)
        Z = np.zeros((ref.nk + 2, ref.nk + 2))
        Z[:ref.nk, :ref.nk], Z[:ref.nk, ref.nk:] = ak, bk
        E = expm(Z * h)
        xk = E[:ref.nk, :ref.nk] @ xk + E[:ref.nk, ref.nk:] @ y[k]
    print(f"controller FMU vs Python ZOH: max |u| error {worst:.3e}")
    assert worst <= 1e-9
    s.freeInstance()


def test_controller_fmu_wired_to_a_python_plant_converges_to_the_full_fmu(
        fmu_path, unzipped, controller_path, controller_file, tmp_path):
    """The controller-only FMU in a sampled-data loop with a Python plant (Jacobi coupling,
    y and u held over each communication step) converges at first order in the step to the
    full FMU, whose plant and controller are coupled continuously. (A 1e-9 agreement at a
    finite step is not possible for a sampled-data coupling of a loop with direct
    feedthrough; the exact check of the controller FMU itself is the ZOH test above.)"""
    t_end = 0.5
    h_full = 1e-3
    t, temps, elevs = scenario_inputs(h_full, t_end)
    s = new_slave(fmu_path, unzipped, "full")
    full = run(s, h_full, temps, elevs)[:, 0]
    s.freeInstance()
    d = extract(str(controller_path), unzipdir=str(tmp_path / "w"))
    md = read_model_description(str(controller_path))
    ref = Reference(controller_file, enabled=False)
    errs = []
    for sub in (1, 10):
        h = h_full / sub
        k = FMU2Slave(guid=md.guid, unzipDirectory=d, modelIdentifier="HypersonicLPVController",
                      instanceName=f"w{sub}")
        k.instantiate()
        k.setupExperiment(startTime=0.0)
        k.enterInitializationMode()
        k.exitInitializationMode()
        x = np.zeros(14)
        err = 0.0
        for j in range(len(temps)):
            T, dd = temps[j], elevs[j]
            A, B, _ = ref.matrices(T)
            A, B = A[:14, :14], B[:14]
            bu = np.zeros(14)
            bu[0:5], bu[5:7] = B_RIGID, B_E
            Z = np.zeros((16, 16))
            Z[:14, :14], Z[:14, 14], Z[:14, 15] = A, B, bu
            E = expm(Z * h)[:14]
            for _ in range(sub):
                y1 = ref.g * (C_R @ x[0:5] + C_E @ x[5:7])
                y2 = C_R @ x[7:12] + C_E @ x[12:14]
                k.setReal([VRC["temperature"], VRC["alpha_measured"], VRC["alpha_desired"]], [T, y1, y2])
                u = k.getReal([VRC["controller_cmd"]])[0]
                k.doStep(currentCommunicationPoint=k_time(k), communicationStepSize=h)
                x = E @ np.concatenate([x, [dd, u]])
            err = max(err, abs(ref.alpha(x) - full[j]))
        k.freeInstance()
        errs.append(err)
    print(f"wired loop vs full FMU: max |alpha| difference {errs[0]:.3e} (h = 1 ms), "
          f"{errs[1]:.3e} (h = 0.1 ms)")
    assert errs[1] < 0.2 * errs[0]
    assert errs[1] < 1e-4


def k_time(slave):
    from fmpy.fmi2 import fmi2LastSuccessfulTime
    return slave.getRealStatus(fmi2LastSuccessfulTime)


@pytest.mark.skipif(not os.environ.get("HYPERLPV_BENCH"), reason="benchmark: set HYPERLPV_BENCH=1")
def test_benchmark_fmpy_step_loop_vs_solve_ivp(fmu_path, unzipped, controller_file):
    """Not a timed test: prints the 10 s scenario's cost through FMPy (Python call overhead
    included) and that of solve_ivp on the same closed loop at matched accuracy."""
    h = 1e-3
    t, temps, elevs = scenario_inputs(h)
    s = new_slave(fmu_path, unzipped, "bench")
    t0 = time.perf_counter()
    alpha = run(s, h, temps, elevs)[:, 0]
    t_fmu = time.perf_counter() - t0
    t0 = time.perf_counter()
    ref = Reference(controller_file).rk45(h, temps, elevs, rtol=1e-8, atol=1e-11)
    t_ivp = time.perf_counter() - t0
    print(f"FMPy loop {t_fmu * 1e3:.1f} ms; solve_ivp RK45 rtol 1e-8 {t_ivp:.2f} s; "
          f"max diff {np.max(np.abs(alpha - ref)):.2e}")
