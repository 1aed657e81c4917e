"""The results table (CSV) and the summary (JSON) (docs/campaign.md §2, §7).

CSV, not Parquet: it needs no extra dependency (pyarrow is about 40 MB of wheels for one
table), any tool reads it, and `repr(float)` writes the shortest decimal that reads back to
the same double, so the bit-identity of two runs is checked on the file itself.
"""

from __future__ import annotations

import csv
import json
import math
import os
from pathlib import Path

from .config import PARAMETERS
from .metrics import METRICS

COLUMNS = ("sample",) + PARAMETERS + ("status",) + METRICS + ("message",)


def _num(x: float) -> str:
    return "nan" if math.isnan(x) else repr(float(x))


def write_rows(path: Path, rows: list) -> None:
    """One line per sample, in sample order; failed rows carry the FMU's message and nan
    metrics."""
    tmp = path.with_suffix(path.suffix + ".tmp")
    with open(tmp, "w", newline="") as f:
        w = csv.writer(f, lineterminator="\n")
        w.writerow(COLUMNS)
        for r in rows:
            w.writerow([r.index, *map(_num, r.parameters), "ok" if r.ok else "failed",
                        *map(_num, r.values), r.message])
    os.replace(tmp, path)


def read_rows(path: Path) -> list:
    """The table back as dicts (numbers as float), for tests and tools."""
    with open(path, newline="") as f:
        out = []
        for d in csv.DictReader(f):
            for k in PARAMETERS + METRICS:
                d[k] = float(d[k])
            d["sample"] = int(d["sample"])
            out.append(d)
        return out


def write_json(path: Path, data: dict) -> None:
    """JSON with NaN written as null (strict JSON)."""
    def clean(x):
        if isinstance(x, float) and not math.isfinite(x):
            return None
        if isinstance(x, dict):
            return {k: clean(v) for k, v in x.items()}
        if isinstance(x, (list, tuple)):
            return [clean(v) for v in x]
        return x
    tmp = path.with_suffix(path.suffix + ".tmp")
    tmp.write_text(json.dumps(clean(data), indent=2, allow_nan=False) + "\n")
    os.replace(tmp, path)
