"""The campaign file (TOML), read and validated (docs/campaign.md §1).

Every refusal is a `CampaignError` naming the key at fault. Unknown keys are refused (a typo
must not silently fall back to a default). Paths are relative to the campaign file.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

from .fmu import DELTAS, FmuError, Interface, read_interface
from .scenario import Scenario

DEFAULT_STEP_S = 0.01
DEFAULT_STOP_S = 10.0
PARAMETERS = DELTAS + ("temperature_start_degF", "temperature_rate_degF_per_s")
OPTIMIZERS = ("differential_evolution",)


class CampaignError(Exception):
    """A campaign file (or an option) that cannot be run; the message names what is wrong."""


@dataclass(frozen=True)
class Distribution:
    """A parameter's distribution: uniform on [low, high] or fixed (low == high == value)."""

    kind: str
    low: float
    high: float

    @property
    def nominal(self) -> float:
        """The value used by the nominal run (the middle of the range)."""
        return 0.5 * (self.low + self.high)


@dataclass(frozen=True)
class WorstCase:
    """Settings of the worst-case search (docs/campaign.md §5)."""

    optimizer: str = "differential_evolution"
    maxiter: int = 10
    popsize: int = 5
    seed: int | None = None


@dataclass(frozen=True)
class Campaign:
    """A validated campaign."""

    path: Path
    fmu_path: Path
    samples: int
    seed: int
    scenario: Scenario
    distributions: dict
    worst_case: WorstCase = field(default_factory=WorstCase)
    interface: Interface | None = None


def _err(where: str, msg: str) -> CampaignError:
    return CampaignError(f"{where}: {msg}")


def _check_keys(table: dict, allowed: set, where: str) -> None:
    unknown = sorted(set(table) - allowed)
    if unknown:
        raise _err(where, f"unknown key(s) {', '.join(map(repr, unknown))}; allowed: "
                   f"{', '.join(sorted(allowed))}")


def _number(table: dict, key: str, where: str, default=None) -> float:
    if key not in table:
        if default is None:
            raise _err(where, f"missing key '{key}'")
        return float(default)
    v = table[key]
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        raise _err(f"{where}.{key}", f"must be a finite number, got {v!r}")
    return float(v)


def _integer(table: dict, key: str, where: str, default=None, minimum=1) -> int:
    if key not in table:
        if default is None:
            raise _err(where, f"missing key '{key}'")
        return default
    v = table[key]
    if isinstance(v, bool) or not isinstance(v, int) or v < minimum:
        raise _err(f"{where}.{key}", f"must be an integer >= {minimum}, got {v!r}")
    return v


def _range(table: dict, key: str, where: str) -> Distribution:
    """A number (fixed) or [low, high] (uniform)."""
    if key not in table:
        raise _err(where, f"missing key '{key}'")
    v = table[key]
    if isinstance(v, list):
        if len(v) != 2:
            raise _err(f"{where}.{key}", f"must be a number or [low, high], got {v!r}")
        lo = _number({"low": v[0]}, "low", f"{where}.{key}")
        hi = _number({"high": v[1]}, "high", f"{where}.{key}")
        if lo > hi:
            raise _err(f"{where}.{key}", f"low {lo} > high {hi}")
        return Distribution("uniform" if lo < hi else "fixed", lo, hi)
    x = _number(table, key, where)
    return Distribution("fixed", x, x)


def _delta(table, name: str, interface: Interface) -> Distribution:
    where = f"deltas.{name}"
    if not isinstance(table, dict):
        raise _err(where, "must be a table, e.g. { distribution = \"uniform\", low = -1, high = 1 }")
    lo_ok, hi_ok = interface.ranges[name]
    kind = table.get("distribution")
    if kind == "uniform":
        _check_keys(table, {"distribution", "low", "high"}, where)
        lo, hi = _number(table, "low", where), _number(table, "high", where)
        if lo >= hi:
            raise _err(where, f"low {lo} must be < high {hi}")
    elif kind == "fixed":
        _check_keys(table, {"distribution", "value"}, where)
        lo = hi = _number(table, "value", where)
    else:
        raise _err(f"{where}.distribution", f"must be \"uniform\" or \"fixed\", got {kind!r}")
    for v in (lo, hi):
        if not lo_ok <= v <= hi_ok:
            raise _err(where, f"{v} is outside [{lo_ok:g}, {hi_ok:g}], the range of the FMU's "
                       f"parameter {name} (normalized uncertainty, docs/fmu.md §2)")
    return Distribution(kind, lo, hi)


def load(path: str | Path) -> Campaign:
    """Read and validate a campaign file; the FMU must exist and be a HypersonicLPV FMU."""
    path = Path(path)
    try:
        raw = tomllib.loads(path.read_text())
    except FileNotFoundError:
        raise CampaignError(f"{path}: campaign file not found") from None
    except tomllib.TOMLDecodeError as e:
        raise CampaignError(f"{path}: not valid TOML ({e})") from None
    top = {"fmu", "samples", "seed", "communication_step_s", "stop_time_s", "deltas",
           "temperature", "elevon_cmd", "worst_case"}
    _check_keys(raw, top, str(path))
    if "fmu" not in raw or not isinstance(raw["fmu"], str):
        raise _err(str(path), "missing key 'fmu' (the FMU's path, relative to this file)")
    fmu_path = (path.parent / raw["fmu"]).resolve()
    if not fmu_path.is_file():
        raise CampaignError(f"fmu: FMU file not found: {fmu_path}")
    try:
        interface = read_interface(fmu_path)
    except FmuError as e:
        raise CampaignError(f"fmu: {e}") from None

    samples = _integer(raw, "samples", "campaign")
    seed = _integer(raw, "seed", "campaign", minimum=0)
    step = _number(raw, "communication_step_s", "campaign", DEFAULT_STEP_S)
    stop = _number(raw, "stop_time_s", "campaign", DEFAULT_STOP_S)
    if step <= 0 or stop <= 0:
        raise _err("campaign", "communication_step_s and stop_time_s must be positive")
    n_steps = round(stop / step)
    if n_steps < 1 or abs(n_steps * step - stop) > 1e-9 * stop:
        raise _err("campaign.communication_step_s",
                   f"{step} s does not divide stop_time_s = {stop} s into whole steps")

    deltas = raw.get("deltas", {})
    if not isinstance(deltas, dict):
        raise _err("deltas", "must be a table")
    _check_keys(deltas, set(DELTAS), "deltas")
    dists = {}
    for name in DELTAS:
        dists[name] = (_delta(deltas[name], name, interface) if name in deltas
                       else Distribution("fixed", 0.0, 0.0))

    temp = raw.get("temperature")
    if not isinstance(temp, dict):
        raise _err(str(path), "missing table [temperature]")
    _check_keys(temp, {"kind", "start_degF", "rate_degF_per_s"}, "temperature")
    if temp.get("kind", "ramp") != "ramp":
        raise _err("temperature.kind", f"only \"ramp\" is available (the system SSP's thermal "
                   f"model has not landed), got {temp.get('kind')!r}")
    dists["temperature_start_degF"] = _range(temp, "start_degF", "temperature")
    dists["temperature_rate_degF_per_s"] = _range(temp, "rate_degF_per_s", "temperature")

    el = raw.get("elevon_cmd")
    if not isinstance(el, dict):
        raise _err(str(path), "missing table [elevon_cmd]")
    _check_keys(el, {"kind", "amplitude_rad", "start_s", "duration_s"}, "elevon_cmd")
    kind = el.get("kind", "step")
    if kind not in ("step", "doublet"):
        raise _err("elevon_cmd.kind", f"must be \"step\" or \"doublet\", got {kind!r}")
    amp = _number(el, "amplitude_rad", "elevon_cmd")
    lo_d, hi_d = interface.ranges["elevon_cmd"]
    if not all(lo_d <= v <= hi_d for v in ((amp, -amp) if kind == "doublet" else (amp,))):
        raise _err("elevon_cmd.amplitude_rad",
                   f"{amp} is outside the FMU's elevon_cmd range [{lo_d:g}, {hi_d:g}] rad")
    if amp == 0:
        raise _err("elevon_cmd.amplitude_rad", "must be non-zero (the L2 gain divides by it)")
    start = _number(el, "start_s", "elevon_cmd", 0.0)
    duration = _number(el, "duration_s", "elevon_cmd", 1.0 if kind == "doublet" else 0.0)
    if kind == "step" and "duration_s" in el:
        raise _err("elevon_cmd.duration_s", "only a doublet has a duration")
    if kind == "doublet" and duration <= 0:
        raise _err("elevon_cmd.duration_s", "must be positive")
    if not 0 <= start < n_steps * step:
        raise _err("elevon_cmd.start_s", f"must lie in [0, {stop}) s")
    scenario = Scenario(step, n_steps, kind, amp, start, duration)

    wc = raw.get("worst_case", {})
    if not isinstance(wc, dict):
        raise _err("worst_case", "must be a table")
    _check_keys(wc, {"optimizer", "maxiter", "popsize", "seed"}, "worst_case")
    opt = wc.get("optimizer", "differential_evolution")
    if opt not in OPTIMIZERS:
        raise _err("worst_case.optimizer", f"must be one of {OPTIMIZERS}, got {opt!r}")
    worst = WorstCase(opt, _integer(wc, "maxiter", "worst_case", 10),
                      _integer(wc, "popsize", "worst_case", 5),
                      _integer(wc, "seed", "worst_case", seed, minimum=0))
    return Campaign(path, fmu_path, samples, seed, scenario, dists, worst, interface)
