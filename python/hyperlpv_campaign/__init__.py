"""Monte Carlo and worst-case campaigns of the HypersonicLPV FMU on Dask (docs/campaign.md).

Modules, one idea each: `config` (the campaign TOML, validated), `sampling` (all sample
parameters drawn on the client from one seeded generator), `scenario` (input histories of a
sample), `fmu` (the FMU's C functions through ctypes, one load per worker process), `metrics`
(per-sample metrics), `bounds` (certificates read from the controller file inside the FMU),
`runner` (Dask or serial execution, worst-case search), `output` (CSV and summary), `figure`,
`cli`.
"""

__version__ = "0.1.0"
