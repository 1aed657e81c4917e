"""Input histories of one sample: the temperature trajectory and the elevon command, sampled
at the communication points t_k = k h, k = 0..n-1, and held over each step (docs/fmu.md §4,
docs/campaign.md §2)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class SampleInputs:
    """Inputs of one run: one value per communication step."""

    step_s: float
    temperature: np.ndarray
    elevon_cmd: np.ndarray


@dataclass(frozen=True)
class Scenario:
    """What every sample shares: the step, the horizon and the elevon command."""

    step_s: float
    n_steps: int
    elevon_kind: str
    amplitude_rad: float
    start_s: float
    duration_s: float

    def times(self) -> np.ndarray:
        """Communication points t_k = k h (computed as products, never accumulated)."""
        return np.arange(self.n_steps) * self.step_s

    def elevon_cmd(self) -> np.ndarray:
        """The elevon command d(t_k): a step of `amplitude_rad` at `start_s`, or a doublet
        (+amplitude for `duration_s`, then -amplitude for `duration_s`, then 0)."""
        t = self.times()
        a = self.amplitude_rad
        if self.elevon_kind == "step":
            return np.where(t >= self.start_s, a, 0.0)
        t1, t2 = self.start_s + self.duration_s, self.start_s + 2 * self.duration_s
        return np.where(t < self.start_s, 0.0, np.where(t < t1, a, np.where(t < t2, -a, 0.0)))

    def inputs(self, start_degF: float, rate_degF_per_s: float,
               elevon_cmd: np.ndarray | None = None) -> SampleInputs:
        """One sample's inputs: the temperature ramp T(t_k) = start + rate t_k (not clipped:
        a ramp that leaves the FMU's range is refused by the FMU and recorded as failed)."""
        t = self.times()
        d = self.elevon_cmd() if elevon_cmd is None else elevon_cmd
        return SampleInputs(self.step_s, start_degF + rate_degF_per_s * t, d)
