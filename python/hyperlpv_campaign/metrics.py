"""Per-sample metrics of a run (docs/campaign.md §2), from the outputs at t_1..t_n."""

from __future__ import annotations

import numpy as np

from .fmu import OUTPUTS

METRICS = ("peak_error_rad", "rms_error_rad", "l2_gain", "peak_elevon_rad",
           "peak_controller_cmd_rad")
_I = {n: i for i, n in enumerate(OUTPUTS)}


def tracking_error(outputs: np.ndarray) -> np.ndarray:
    """e = alpha - alpha_desired at the communication points."""
    return outputs[:, _I["alpha"]] - outputs[:, _I["alpha_desired"]]


def compute(outputs: np.ndarray, elevon_cmd: np.ndarray) -> tuple:
    """peak |e|, RMS e, the L2 gain ||e||_2 / ||d||_2 over the run (both norms by the same
    rectangle rule with the step h, which cancels: sqrt(sum e_k^2 / sum d_k^2), e at t_{k+1}
    after the command d_k held over [t_k, t_{k+1})), peak |elevon| (v = d + u) and peak
    |controller_cmd| (u)."""
    e = tracking_error(outputs)
    peak = float(np.max(np.abs(e)))
    rms = float(np.sqrt(np.mean(e * e)))
    gain = float(np.sqrt(np.sum(e * e) / np.sum(elevon_cmd * elevon_cmd)))
    return (peak, rms, gain, float(np.max(np.abs(outputs[:, _I["elevon"]]))),
            float(np.max(np.abs(outputs[:, _I["controller_cmd"]]))))
