"""Bad input to the campaign runner (issue 16 item 6, docs/campaign.md §8): each gives a clear
message naming what is wrong, exit status 2; a sample the FMU refuses is a failed row with
the FMU's message and the run goes on."""

import json
import os
import zipfile
from pathlib import Path

import pytest

pytest.importorskip("distributed")
from hyperlpv_campaign import cli, config, output  # noqa: E402
from test_campaign import campaign_text, fmu_path  # noqa: E402,F401  (the session fixture)


def _campaign(tmp_path, fmu, **kw):
    p = tmp_path / "c.toml"
    p.write_text(campaign_text(os.path.relpath(fmu, tmp_path), **kw))
    return p


def _fails(capsys, path, *extra):
    assert cli.main([str(path), "--serial", "--no-figure", *extra]) == 2
    return capsys.readouterr().err


def test_unknown_keys_are_named(tmp_path, fmu_path, capsys):
    p = _campaign(tmp_path, fmu_path, extra="sample = 3")
    err = _fails(capsys, p)
    assert "unknown key(s) 'sample'" in err
    p = _campaign(tmp_path, fmu_path, temperature='kind = "ramp"\nstart_degF = 0\n'
                  'rate_degF_per_s = 100\nslope = 2')
    assert "temperature: unknown key(s) 'slope'" in _fails(capsys, p)
    p = _campaign(tmp_path, fmu_path, deltas='delta_damping = { distribution = "uniform", '
                  'low = -1, high = 1, mean = 0 }')
    assert "deltas.delta_damping: unknown key(s) 'mean'" in _fails(capsys, p)
    p = _campaign(tmp_path, fmu_path, deltas='delta_dampign = { distribution = "fixed", value = 0 }')
    assert "deltas: unknown key(s) 'delta_dampign'" in _fails(capsys, p)


def test_deltas_outside_the_unit_box(tmp_path, fmu_path, capsys):
    p = _campaign(tmp_path, fmu_path, deltas='delta_frequency = { distribution = "uniform", '
                  'low = -1.5, high = 1 }')
    err = _fails(capsys, p)
    assert "deltas.delta_frequency: -1.5 is outside [-1, 1]" in err
    p = _campaign(tmp_path, fmu_path, deltas='delta_mode_shape = { distribution = "fixed", value = 2 }')
    assert "deltas.delta_mode_shape: 2.0 is outside [-1, 1]" in _fails(capsys, p)
    p = _campaign(tmp_path, fmu_path, deltas='delta_damping = { distribution = "normal", '
                  'low = 0, high = 1 }')
    assert "deltas.delta_damping.distribution: must be \"uniform\" or \"fixed\"" in _fails(capsys, p)


def test_missing_and_invalid_fmu(tmp_path, fmu_path, capsys):
    p = tmp_path / "c.toml"
    p.write_text(campaign_text("nowhere/HypersonicLPV.fmu"))
    err = _fails(capsys, p)
    assert "FMU file not found" in err and str(tmp_path / "nowhere") in err
    bad = tmp_path / "bad.fmu"
    bad.write_text("not a zip")
    p.write_text(campaign_text("bad.fmu"))
    assert "bad.fmu: not a valid FMU" in _fails(capsys, p)
    empty = tmp_path / "empty.fmu"
    with zipfile.ZipFile(empty, "w") as z:
        z.writestr("readme.txt", "x")
    p.write_text(campaign_text("empty.fmu"))
    assert "empty.fmu: not a valid FMU" in _fails(capsys, p)
    ctl = fmu_path.with_name("HypersonicLPVController.fmu")
    if ctl.exists():  # the controller-only FMU is an FMU, but not the closed loop
        p.write_text(campaign_text(os.path.relpath(ctl, tmp_path)))
        assert "has no Real variable 'elevon_cmd'" in _fails(capsys, p)


def test_other_refusals(tmp_path, fmu_path, capsys):
    p = _campaign(tmp_path, fmu_path, step=0.003)
    assert "does not divide stop_time_s" in _fails(capsys, p)
    p = _campaign(tmp_path, fmu_path, temperature='kind = "ssp"\nstart_degF = 0\nrate_degF_per_s = 1')
    assert "temperature.kind: only \"ramp\"" in _fails(capsys, p)
    p = tmp_path / "broken.toml"
    p.write_text("fmu = ")
    assert "not valid TOML" in _fails(capsys, p)
    assert "campaign file not found" in _fails(capsys, tmp_path / "none.toml")
    p = _campaign(tmp_path, fmu_path)
    assert "--samples must be >= 1" in _fails(capsys, p, "--samples", "0")
    text = p.read_text().replace("amplitude_rad = 0.1", "amplitude_rad = 0.7")
    p.write_text(text)
    assert "elevon_cmd.amplitude_rad: 0.7 is outside the FMU's elevon_cmd range" in _fails(capsys, p)


def test_a_refused_sample_is_a_failed_row_and_the_run_goes_on(tmp_path, fmu_path):
    """Ramps up to 700 degF/s from up to 1000 degF leave the FMU's temperature range
    [0, 5000] before 10 s for some samples: the FMU refuses the input (fmi2Discard), the row
    is failed with the FMU's message, the other samples run."""
    p = _campaign(tmp_path, fmu_path, samples=30,
                  temperature='kind = "ramp"\nstart_degF = [0.0, 1000.0]\n'
                  'rate_degF_per_s = [100.0, 700.0]')
    out = tmp_path / "out"
    assert cli.main([str(p), "--serial", "--out", str(out), "--no-figure"]) == 0
    rows = output.read_rows(out / "results.csv")
    camp = config.load(p)
    t_last = (camp.scenario.n_steps - 1) * camp.scenario.step_s
    leaves = [r["temperature_start_degF"] + r["temperature_rate_degF_per_s"] * t_last > 5000
              for r in rows]
    assert 0 < sum(leaves) < len(rows)
    for r, bad in zip(rows, leaves):
        assert (r["status"] == "failed") == bad
        if bad:
            assert "fmi2Discard" in r["message"] and "'temperature'" in r["message"]
            assert r["peak_error_rad"] != r["peak_error_rad"]  # nan
        else:
            assert r["message"] == "" and r["peak_error_rad"] > 0
    s = json.loads((out / "summary.json").read_text())
    assert s["failed"] == sum(leaves) and s["samples"] == 30
    assert "fmi2Discard" in s["failed_examples"][0]["message"]
    # the Python stepping loop refuses the same samples with the same message
    from hyperlpv_campaign.fmu import FmuCache, SampleRefused, fmu_sha256
    data = fmu_path.read_bytes()
    cache = FmuCache(str(tmp_path / "cache"))
    fmu = cache.get(fmu_sha256(data), data)
    bad = next(r for r in rows if r["status"] == "failed")
    inputs = camp.scenario.inputs(bad["temperature_start_degF"],
                                  bad["temperature_rate_degF_per_s"])
    deltas = [bad[k] for k in config.DELTAS]
    with pytest.raises(SampleRefused) as e:
        fmu.simulate(deltas, inputs, native=False)
    assert str(e.value) == bad["message"]
    cache.close()
    assert Path(out / "results.csv").exists()
