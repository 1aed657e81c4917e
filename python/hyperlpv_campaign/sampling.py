"""All sample parameters, drawn on the client from one seeded generator before the samples
are split into batches, so a sample's parameters do not depend on the number of workers or
the batch size (docs/campaign.md §3)."""

from __future__ import annotations

import numpy as np

from .config import PARAMETERS, Campaign


def draw(campaign: Campaign, samples: int) -> np.ndarray:
    """(samples, len(PARAMETERS)) parameters: numpy's PCG64 seeded with the campaign seed,
    one column after the other in PARAMETERS order (uniform draws; fixed columns use no
    draws)."""
    rng = np.random.Generator(np.random.PCG64(campaign.seed))
    cols = []
    for name in PARAMETERS:
        d = campaign.distributions[name]
        if d.kind == "uniform":
            cols.append(rng.uniform(d.low, d.high, samples))
        else:
            cols.append(np.full(samples, d.low))
    return np.column_stack(cols)


def nominal(campaign: Campaign) -> np.ndarray:
    """The nominal sample: every parameter at the middle of its range (deltas 0 for the
    symmetric default ranges)."""
    return np.array([campaign.distributions[n].nominal for n in PARAMETERS])
