"""The campaign figure (docs/campaign.md §7): histogram of the measured L2 gain with the
physical-loop bound as a line when one applies, histogram of the peak tracking error, and the
worst trajectory over the nominal one. matplotlib with the Agg backend (no display)."""

from __future__ import annotations

from pathlib import Path

import numpy as np


def write(path: Path, gains, peaks, bound: dict, worst_traj, nominal_traj, worst_label: str):
    """Write the three-panel PNG."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(1, 3, figsize=(15, 4.2))
    ax[0].hist(gains, bins=40, color="tab:blue")
    ax[0].set_xlabel("measured L2 gain ||alpha - alpha_des||_2 / ||elevon_cmd||_2")
    ax[0].set_ylabel("samples")
    if bound.get("value") is not None:
        ax[0].axvline(bound["value"], color="tab:red",
                      label=f"certified physical-loop bound {bound['value']:.4g} "
                            f"({bound['delta_range']})")
        ax[0].legend(fontsize=8)
    else:
        ax[0].set_title("no certified physical-loop L2 bound in the controller file",
                        fontsize=9)
    ax[1].hist(peaks, bins=40, color="tab:green")
    ax[1].set_xlabel("peak |alpha - alpha_desired| (rad)")
    ax[1].set_title("gamma_certified (w -> z) is not this operator: not drawn", fontsize=9)
    ax[2].plot(nominal_traj[:, 0], nominal_traj[:, 1], color="0.4", label="nominal")
    ax[2].plot(worst_traj[:, 0], worst_traj[:, 1], color="tab:red", label=worst_label)
    ax[2].set_xlabel("t (s)")
    ax[2].set_ylabel("alpha - alpha_desired (rad)")
    ax[2].legend(fontsize=8)
    for a in ax:
        a.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return np.isfinite(gains).sum()
