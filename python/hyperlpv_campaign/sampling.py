"""All sample parameters, drawn on the client from one seeded generator before the samples
are split into batches, so a sample's parameters do not depend on the number of workers or
the batch size (docs/campaign.md §3)."""

from __future__ import annotations

import numpy as np

from .config import PARAMETERS, Campaign


def draw(campaign: Campaign, samples: int) -> np.ndarray:
    """(samples, len(PARAMETERS)) parameters. numpy's PCG64 seeded with the campaign seed
    draws a (samples, m) matrix of U[0, 1) row by row, m the number of uniform parameters (in
    PARAMETERS order); column j becomes low + (high - low) u. Row i uses the i-th m draws
    only, so the first N samples are the same for any sample count >= N. Fixed parameters
    use no draws."""
    uniform = [n for n in PARAMETERS if campaign.distributions[n].kind == "uniform"]
    rng = np.random.Generator(np.random.PCG64(campaign.seed))
    u = rng.random((samples, len(uniform)))
    out = np.empty((samples, len(PARAMETERS)))
    for j, name in enumerate(PARAMETERS):
        d = campaign.distributions[name]
        if d.kind == "uniform":
            out[:, j] = d.low + (d.high - d.low) * u[:, uniform.index(name)]
        else:
            out[:, j] = d.low
    return out


def nominal(campaign: Campaign) -> np.ndarray:
    """The nominal sample: every parameter at the middle of its range (deltas 0 for the
    symmetric default ranges)."""
    return np.array([campaign.distributions[n].nominal for n in PARAMETERS])
