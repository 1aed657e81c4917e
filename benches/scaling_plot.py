"""Plot of benches/scaling.rs output (issue 17, item 4): time against the number of states (one
line per vertex count) and against the vertex count (one line per mode count), log-log, with
the fitted growth exponents in the legend. Solid: Rust synthesis + certificate; dotted (left
panel only): the Rust synthesis alone; dashed: the cvxpy + Clarabel decoupled route (synthesis
only) where the run had `--cvxpy`.

Usage: .venv/bin/python benches/scaling_plot.py target/scaling.json [OUT.png]
"""

import json
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

ROUTES = {
    "rust": ("o-", "Rust", lambda r: r["seconds"] if r.get("ok") else None),
    "rust_synthesis": (
        "x:", "Rust synthesis only",
        lambda r: r.get("synthesis_s") if r.get("ok") else None,
    ),
    "cvxpy": ("s--", "cvxpy", lambda r: (r.get("cvxpy") or {}).get("seconds")
              if (r.get("cvxpy") or {}).get("ok") else None),
}


def fit(fits, route, key, value, exponent):
    return next((f[exponent] for f in fits if f.get("route", "rust") == route
                 and f.get(key) == value and exponent in f), None)


def main() -> None:
    src = sys.argv[1]
    out = sys.argv[2] if len(sys.argv) > 2 else src.replace(".json", ".png")
    data = json.load(open(src))
    fits = data["fits"]
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 4.5))
    for route, (style, name, time) in ROUTES.items():
        rows = [(r, time(r)) for r in data["rows"] if time(r) is not None]
        for v in sorted({r["vertices"] for r, _ in rows}):
            pts = sorted((r["states"], t) for r, t in rows if r["vertices"] == v)
            a = fit(fits, route, "vertices", v, "exponent_states")
            lab = f"{name}, {v} vertices" + (f" (slope {a:.2f})" if a is not None else "")
            ax1.loglog(*zip(*pts), style, color=f"C{v.bit_length() - 2}", label=lab)
        if route == "rust_synthesis":
            continue
        for m in sorted({r["modes"] for r, _ in rows}):
            pts = sorted((r["vertices"], t) for r, t in rows if r["modes"] == m)
            b = fit(fits, route, "modes", m, "exponent_vertices")
            lab = f"{name}, {m} modes" + (f" (slope {b:.2f})" if b is not None else "")
            ax2.loglog(*zip(*pts), style, color=f"C{m - 1}", label=lab)
    ax1.set_xlabel("states")
    ax1.set_ylabel("time (s): Rust synthesis + certificate, cvxpy synthesis")
    ax1.legend(fontsize=7)
    ax1.grid(True, which="both", alpha=0.3)
    ax2.set_xlabel("vertices")
    ax2.legend(fontsize=7)
    ax2.grid(True, which="both", alpha=0.3)
    fig.suptitle(f"{data.get('coordinates', '')}; load before/after: {data['load_before']} / "
                 f"{data['load_after']}", fontsize=8)
    fig.tight_layout()
    fig.savefig(out, dpi=120)
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
