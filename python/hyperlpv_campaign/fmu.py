"""The closed-loop FMU driven through its FMI 2.0 C functions with ctypes (docs/campaign.md §4).

FMPy unpacks the FMU and reads its modelDescription (value references and ranges come from
there, the FMU's single source of truth, docs/fmu.md §2); the stepping loop runs in C
(`_batch.c`, given the FMU's function pointers) or, when that was not built, in Python calling
the C functions through ctypes with preallocated arrays; both avoid the per-call checks and
conversions of FMPy's FMU2Slave wrappers and give the same bits (benches/campaign_bench.py
measures both).

An `FmuCache` holds, per FMU content hash and per thread, one loaded library and one
instance, reused across samples with fmi2Reset; a Dask worker owns one cache (a worker
plugin, `runner.FmuCachePlugin`), a serial run makes its own. Platform: linux64 (the FMU's
only platform, docs/fmu.md §8).
"""

from __future__ import annotations

import ctypes
import hashlib
import os
import tempfile
import threading
import zipfile
from ctypes import (CFUNCTYPE, POINTER, Structure, c_char_p, c_double, c_int, c_size_t,
                    c_uint, c_void_p)
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .scenario import SampleInputs

# FMI 2.0 status codes (fmi2FunctionTypes.h)
STATUS_NAMES = {0: "fmi2OK", 1: "fmi2Warning", 2: "fmi2Discard", 3: "fmi2Error",
                4: "fmi2Fatal", 5: "fmi2Pending"}
_FMI2_COSIMULATION = 1

# The variables a campaign reads and writes (names of docs/fmu.md §2; references are looked
# up in the modelDescription by these names).
INPUTS = ("temperature", "elevon_cmd")
DELTAS = ("delta_damping", "delta_frequency", "delta_mode_shape")
OUTPUTS = ("alpha", "alpha_desired", "elevon", "controller_cmd")

# The FMU always calls the logger as logger(env, name, status, category, "%s", message): on
# x86-64 System V the variadic message travels in the sixth integer register, like a sixth
# fixed argument, so a six-argument callback type reads it.
_LOGGER = CFUNCTYPE(None, c_void_p, c_char_p, c_int, c_char_p, c_char_p, c_char_p)
_ALLOC = CFUNCTYPE(c_void_p, c_size_t, c_size_t)
_FREE = CFUNCTYPE(None, c_void_p)
_STEP_FINISHED = CFUNCTYPE(None, c_void_p, c_int)


class _Callbacks(Structure):
    _fields_ = [("logger", _LOGGER), ("allocateMemory", _ALLOC), ("freeMemory", _FREE),
                ("stepFinished", _STEP_FINISHED), ("componentEnvironment", c_void_p)]


class FmuError(Exception):
    """The FMU file is missing, invalid, or cannot be loaded or instantiated."""


class SampleRefused(Exception):
    """The FMU refused a sample (a status other than fmi2OK); carries the FMU's messages."""


def fmu_sha256(data: bytes) -> str:
    """Content hash that names an FMU in the worker caches."""
    return hashlib.sha256(data).hexdigest()


@dataclass(frozen=True)
class Interface:
    """Value references and ranges read from the modelDescription."""

    model_identifier: str
    guid: str
    vr: dict
    ranges: dict


def read_interface(fmu_path: Path) -> Interface:
    """Read the variables a campaign needs from the FMU's modelDescription; FmuError naming
    what is missing otherwise."""
    from fmpy import read_model_description
    try:
        md = read_model_description(str(fmu_path))
    except Exception as e:  # FMPy raises a variety of types for a bad zip / XML
        raise FmuError(f"{fmu_path}: not a valid FMU ({e})") from e
    if md.coSimulation is None:
        raise FmuError(f"{fmu_path}: the FMU has no co-simulation interface")
    by_name = {v.name: v for v in md.modelVariables}
    vr, ranges = {}, {}
    for name in INPUTS + DELTAS + OUTPUTS:
        v = by_name.get(name)
        if v is None or v.type != "Real":
            raise FmuError(f"{fmu_path}: the FMU has no Real variable '{name}' "
                           "(a HypersonicLPV closed-loop FMU is expected, docs/fmu.md §2)")
        vr[name] = v.valueReference
        lo = float(v.min) if v.min is not None else -np.inf
        hi = float(v.max) if v.max is not None else np.inf
        ranges[name] = (lo, hi)
    return Interface(md.coSimulation.modelIdentifier, md.guid, vr, ranges)


def check_fmu_bytes(data: bytes, where: str) -> None:
    """FmuError unless `data` is a zip with a modelDescription.xml."""
    import io
    try:
        with zipfile.ZipFile(io.BytesIO(data)) as z:
            if "modelDescription.xml" not in z.namelist():
                raise FmuError(f"{where}: not an FMU (no modelDescription.xml in the zip)")
    except zipfile.BadZipFile as e:
        raise FmuError(f"{where}: not an FMU (not a zip file: {e})") from e


def native_loop():
    """The C stepping loop (`_batch.c`, built by the package install) as a ctypes function,
    or None when it was not built (then the Python loop runs; same results)."""
    import importlib.util
    spec = importlib.util.find_spec("hyperlpv_campaign._batch")
    if spec is None or not spec.origin:
        return None
    fn = ctypes.CDLL(spec.origin).hyperlpv_campaign_run
    fn.argtypes = [c_void_p, c_void_p, c_void_p, c_void_p, POINTER(c_uint), POINTER(c_uint),
                   c_size_t, POINTER(c_double), POINTER(c_double), c_size_t, c_double,
                   POINTER(c_double), POINTER(c_int), POINTER(c_int)]
    fn.restype = ctypes.c_long
    return fn


class LoadedFmu:
    """One loaded library and one instance of the closed-loop FMU (one thread uses it)."""

    def __init__(self, unzip_dir: Path, fmu_file: Path):
        self.interface = read_interface(fmu_file)
        lib = unzip_dir / "binaries" / "linux64" / f"{self.interface.model_identifier}.so"
        if not lib.is_file():
            raise FmuError(f"the FMU has no linux64 binary ({lib.name})")
        try:
            # PyDLL keeps the GIL across each call: the calls last microseconds, and releasing
            # and re-acquiring the GIL three times a step stalls on the Dask worker's other
            # threads (measured: several times slower per sample in a worker than serially).
            self.dll = ctypes.PyDLL(str(lib))
        except OSError as e:
            raise FmuError(f"cannot load the FMU's library {lib.name}: {e}") from e
        d = self.dll
        comp = c_void_p
        self._instantiate = d.fmi2Instantiate
        self._instantiate.argtypes = [c_char_p, c_int, c_char_p, c_char_p,
                                      POINTER(_Callbacks), c_int, c_int]
        self._instantiate.restype = comp
        sigs = {
            "fmi2SetupExperiment": [comp, c_int, c_double, c_double, c_int, c_double],
            "fmi2EnterInitializationMode": [comp],
            "fmi2ExitInitializationMode": [comp],
            "fmi2Reset": [comp],
            "fmi2FreeInstance": [comp],
            "fmi2SetReal": [comp, POINTER(c_uint), c_size_t, POINTER(c_double)],
            "fmi2GetReal": [comp, POINTER(c_uint), c_size_t, POINTER(c_double)],
            "fmi2DoStep": [comp, c_double, c_double, c_int],
        }
        self.f = {}
        for name, args in sigs.items():
            fn = getattr(d, name)
            fn.argtypes = args
            fn.restype = None if name == "fmi2FreeInstance" else c_int
            self.f[name] = fn
        self.messages: list[str] = []
        libc = ctypes.CDLL(None)
        self._callbacks = _Callbacks(
            _LOGGER(self._log), _ALLOC(ctypes.cast(libc.calloc, c_void_p).value),
            _FREE(ctypes.cast(libc.free, c_void_p).value), _STEP_FINISHED(0), None)
        uri = (unzip_dir / "resources").as_uri().encode()
        self.component = self._instantiate(b"campaign", _FMI2_COSIMULATION,
                                           self.interface.guid.encode(), uri,
                                           ctypes.byref(self._callbacks), 0, 0)
        if not self.component:
            raise FmuError("fmi2Instantiate failed: " + " | ".join(self.messages))
        vr = self.interface.vr
        self._vr_in = (c_uint * 2)(*(vr[n] for n in INPUTS))
        self._vr_out = (c_uint * len(OUTPUTS))(*(vr[n] for n in OUTPUTS))
        self._vr_deltas = (c_uint * 3)(*(vr[n] for n in DELTAS))
        self._fresh = True
        self._native = native_loop()
        self._fn_ptrs = [ctypes.cast(self.f[n], c_void_p)
                         for n in ("fmi2SetReal", "fmi2DoStep", "fmi2GetReal")]

    @property
    def native(self) -> bool:
        """Whether the C stepping loop is available."""
        return self._native is not None

    def _log(self, _env, _name, status, category, _fmt, message):
        text = (message or b"").decode("utf-8", "replace")
        cat = (category or b"").decode("utf-8", "replace")
        self.messages.append(f"[{STATUS_NAMES.get(status, status)} {cat}] {text}")

    def _check(self, status: int, what: str) -> None:
        if status != 0:
            msg = " | ".join(self.messages) or "(no message logged)"
            raise SampleRefused(f"{what} returned {STATUS_NAMES.get(status, status)}: {msg}")

    def simulate(self, deltas, inputs: SampleInputs, native: bool | None = None) -> np.ndarray:
        """Run one sample from t = 0; returns the outputs (n_steps, len(OUTPUTS)) at the
        communication points t_1..t_n (inputs held over each step, docs/fmu.md §4).
        SampleRefused when the FMU returns anything but fmi2OK. The stepping loop runs in C
        when available (`native` None or True), else in Python (`native=False`)."""
        f, c = self.f, self.component
        self.messages.clear()
        if not self._fresh:
            self._check(f["fmi2Reset"](c), "fmi2Reset")
        self._fresh = False
        h = inputs.step_s
        n = len(inputs.temperature)
        self._check(f["fmi2SetupExperiment"](c, 0, 0.0, 0.0, 1, n * h), "fmi2SetupExperiment")
        self._check(f["fmi2EnterInitializationMode"](c), "fmi2EnterInitializationMode")
        dv = (c_double * 3)(*deltas)
        self._check(f["fmi2SetReal"](c, self._vr_deltas, 3, dv), "fmi2SetReal(deltas)")
        self._check(f["fmi2ExitInitializationMode"](c), "fmi2ExitInitializationMode")
        out = np.empty((n, len(OUTPUTS)))
        if native is None:
            native = self._native is not None
        if native:
            return self._simulate_native(inputs, out)
        u = (c_double * 2)()
        y = (c_double * len(OUTPUTS))()
        y_np = np.frombuffer(y, dtype=np.float64)
        set_real, do_step, get_real = f["fmi2SetReal"], f["fmi2DoStep"], f["fmi2GetReal"]
        vr_in, vr_out, n_out = self._vr_in, self._vr_out, len(OUTPUTS)
        temps, cmds = inputs.temperature.tolist(), inputs.elevon_cmd.tolist()
        for k in range(n):
            u[0] = temps[k]
            u[1] = cmds[k]
            s = set_real(c, vr_in, 2, u)
            if s != 0:
                self._check(s, f"fmi2SetReal(inputs) at t = {k * h:.6g} s")
            s = do_step(c, k * h, h, 1)
            if s != 0:
                self._check(s, f"fmi2DoStep at t = {k * h:.6g} s")
            s = get_real(c, vr_out, n_out, y)
            if s != 0:
                self._check(s, f"fmi2GetReal at t = {(k + 1) * h:.6g} s")
            out[k] = y_np
        return out

    def _simulate_native(self, inputs: SampleInputs, out: np.ndarray) -> np.ndarray:
        if self._native is None:
            raise FmuError("the C stepping loop (_batch) is not built")
        dp = POINTER(c_double)
        temps = np.ascontiguousarray(inputs.temperature, dtype=np.float64)
        cmds = np.ascontiguousarray(inputs.elevon_cmd, dtype=np.float64)
        which, status = c_int(-1), c_int(0)
        k = self._native(self.component, *self._fn_ptrs, self._vr_in, self._vr_out,
                         len(OUTPUTS), temps.ctypes.data_as(dp), cmds.ctypes.data_as(dp),
                         len(temps), inputs.step_s, out.ctypes.data_as(dp),
                         ctypes.byref(which), ctypes.byref(status))
        if k >= 0:
            h = inputs.step_s
            what = (f"fmi2SetReal(inputs) at t = {k * h:.6g} s",
                    f"fmi2DoStep at t = {k * h:.6g} s",
                    f"fmi2GetReal at t = {(k + 1) * h:.6g} s")[which.value]
            self._check(status.value, what)
        return out

    def close(self) -> None:
        """Free the instance (the library stays mapped until the process ends)."""
        if self.component:
            self.f["fmi2FreeInstance"](self.component)
            self.component = None


class FmuCache:
    """Loaded FMUs by (content hash, thread): each FMU is unpacked once per process and
    instantiated once per thread, never once per sample."""

    def __init__(self, directory: str | None = None):
        self._dir = Path(directory or tempfile.mkdtemp(prefix="hyperlpv-campaign-"))
        self._lock = threading.Lock()
        self._loaded: dict = {}
        self.loads = 0

    def get(self, digest: str, data: bytes) -> LoadedFmu:
        """The FMU of these bytes for the calling thread, loading it the first time."""
        key = (digest, threading.get_ident())
        with self._lock:
            fmu = self._loaded.get(key)
            if fmu is not None:
                return fmu
            if fmu_sha256(data) != digest:
                raise FmuError("the FMU bytes received do not match their SHA-256")
            check_fmu_bytes(data, "FMU received by the worker")
            base = self._dir / digest[:16]
            fmu_file = base / "model.fmu"
            if not fmu_file.exists():
                base.mkdir(parents=True, exist_ok=True)
                tmp = base / f"model.fmu.{os.getpid()}.tmp"
                tmp.write_bytes(data)
                os.replace(tmp, fmu_file)
                with zipfile.ZipFile(fmu_file) as z:
                    z.extractall(base / "unzipped")
            fmu = LoadedFmu(base / "unzipped", fmu_file)
            self._loaded[key] = fmu
            self.loads += 1
            return fmu

    def close(self) -> None:
        """Free every instance."""
        with self._lock:
            for fmu in self._loaded.values():
                fmu.close()
            self._loaded.clear()
