"""The certificates of the controller the FMU runs (its `resources/controller.json`) and which
experiment each applies to (docs/campaign.md §6).

- `gamma_certified` (docs/controller-file.md §2) is the certified weighted L2 gain of the
  synthesis model's channels w -> z (docs/interconnection.md §1). The campaign measures
  elevon_cmd -> alpha - alpha_desired on the physical loop, a different operator: the two are
  never compared.
- The certified L2 bound of the physical loop, elevon_cmd -> alpha - alpha_desired, when the
  controller file carries one: `certificates.physical_loop` with `claim.kind ==
  "bounded_real"` and `claim.gamma` (docs/controller-file.md §5); its delta range follows from
  `loop_name` (`fmu_physical_loop_uncertain`: the box [-1, 1]^3, `fmu_physical_loop_nominal`:
  deltas 0, docs/simulation.md §7). That bound IS
  comparable with the measured `l2_gain` column (a finite-horizon gain of one input is a lower
  estimate of the induced L2 gain), on the experiment its delta range covers.
- `gamma_robust` (D-K synthesis): holds for uncertainty of size <= 1/gamma_robust on the
  synthesis model's weighted outputs; its dedicated experiment uses the project's simulation
  core, not the FMU. Absent from the file, it is reported as null with that reason.
"""

from __future__ import annotations

import io
import json
import zipfile


def controller_file(fmu_bytes: bytes) -> dict:
    """The controller file packaged in the FMU."""
    with zipfile.ZipFile(io.BytesIO(fmu_bytes)) as z:
        return json.loads(z.read("resources/controller.json"))


def _first(d: dict, keys):
    for k in keys:
        if isinstance(d, dict) and k in d:
            return d[k]
    return None


# the delta range of each physical-loop certificate, by its loop name (docs/simulation.md §7)
LOOP_DELTA_RANGE = {"fmu_physical_loop_uncertain": "box", "fmu_physical_loop_nominal": "nominal"}


def gamma_certified(cf: dict):
    """The synthesis certificate's gamma (controller file format 2:
    `certificates.synthesis.claim.gamma`; older files: the top-level `gamma_certified`)."""
    cert = (cf.get("certificates") or {}).get("synthesis") or {}
    g = (cert.get("claim") or {}).get("gamma")
    return g if g is not None else cf.get("gamma_certified")


def physical_loop_bound(cf: dict) -> dict:
    """{value, delta_range, reason} of the physical-loop L2 bound (value None when absent)."""
    cert = _first(cf.get("certificates") or {}, ["physical_loop"])
    if not isinstance(cert, dict):
        return {"value": None, "delta_range": None,
                "reason": "the controller file has no certificates.physical_loop entry"}
    claim = cert.get("claim") or {}
    if claim.get("kind") != "bounded_real":
        return {"value": None, "delta_range": None,
                "reason": f"certificates.physical_loop.claim.kind is {claim.get('kind')!r}, "
                          "not \"bounded_real\" (no certified L2 bound for that loop)"}
    value = _first(claim, ["gamma", "bound", "value"])
    if not isinstance(value, (int, float)) or isinstance(value, bool) or not value > 0:
        return {"value": None, "delta_range": None,
                "reason": "certificates.physical_loop.claim has no positive gamma/bound/value"}
    rng = LOOP_DELTA_RANGE.get(cert.get("loop_name")) \
        or _first(claim, ["delta_range", "deltas"]) or _first(cert, ["delta_range", "deltas"])
    if rng not in ("nominal", "box"):
        rng_note = (f"delta range {rng!r} not recognized: compared with the nominal run only")
        rng = "nominal"
    else:
        rng_note = ""
    return {"value": float(value), "delta_range": rng, "reason": rng_note}


def compare(cf: dict, rows: list, nominal, l2_index: int) -> dict:
    """The bounds section of the summary: each bound, the experiment it applies to, and
    (for the physical-loop bound) the largest measured gain of that experiment against it."""
    out = {
        "gamma_certified": {
            "value": gamma_certified(cf),
            "operator": "weighted L2 gain of the synthesis model, w -> z "
                        "(docs/interconnection.md §1), over the temperature box",
            "applies_to": "no campaign experiment: the campaign measures elevon_cmd -> "
                          "alpha - alpha_desired on the physical loop, a different operator; "
                          "not compared",
        },
        "gamma_robust": {
            "value": cf.get("gamma_robust"),
            "applies_to": "the dedicated experiment with deltas within 1/gamma_robust on the "
                          "synthesis model's weighted outputs",
            "experiment": "not applicable: no gamma_robust in this controller file"
                          if cf.get("gamma_robust") is None else
                          "not run: the dedicated experiment is not implemented",
        },
    }
    pb = physical_loop_bound(cf)
    entry = {"value": pb["value"], "reason": pb["reason"] or None,
             "operator": "L2 gain elevon_cmd -> alpha - alpha_desired (physical loop)",
             "delta_range": pb["delta_range"]}
    if pb["value"] is not None:
        if pb["delta_range"] == "box":
            exp = [r for r in rows if r.ok] + ([nominal] if nominal.ok else [])
            entry["applies_to"] = "every Monte Carlo sample (deltas in the box [-1, 1]^3) and the nominal run"
        else:
            exp = [nominal] if nominal.ok else []
            entry["applies_to"] = "the nominal run only (deltas = 0)"
        gains = [r.values[l2_index] for r in exp]
        worst = max(gains) if gains else None
        entry["measured_max_l2_gain"] = worst
        entry["ratio_measured_over_bound"] = None if worst is None else worst / pb["value"]
        entry["exceeded"] = None if worst is None else bool(worst > pb["value"])
        entry["exceeding_samples"] = [r.index for r in exp if r.values[l2_index] > pb["value"]]
    else:
        entry["applies_to"] = "no experiment (no bound)"
    out["physical_loop_bound"] = entry
    return out
