"""The Python package does what the command line does, through the same libraries, and the real
binary is run here to check it, value for value (the CLI writes every float in its shortest
round-trip form, so `==` on parsed values means bit-identical):

- `magdamp.linear` gives the scenario's own loop of `magdamp linear` (`own_loop.json`,
  `loop_step.csv`, `loop_frequency_response.csv`), and says so when the loop has no linear form;
- `magdamp.sweep(..., against_passive=True)` gives the rows of `magdamp sweep --against-passive`;
- a scenario giving its hardware by geometry (`[coil.winding]`, `magnet.grade`) shows, checks and
  runs as `magdamp show` / `run` do, and a design study on such a base gives the CLI's
  `candidates.csv` and `pareto.csv`;
- `tuned.toml` of `magdamp tune` reads back (CLI and Python) with no plausibility warning and
  exactly the tuned gains, also for a gain far below its usual size.
"""

from __future__ import annotations

import json
import warnings
from pathlib import Path

import numpy as np
import pytest

import magdamp
from helpers import REPO, cli, read_rows, same_cell, same_number

CONTROL = REPO / "tests/control"


def assert_columns_equal_csv(columns: dict, path: Path):
    """Typed columns (numpy) hold exactly the cells of the CLI's CSV file."""
    header, rows = read_rows(path)
    assert list(columns) == header, path.name
    assert rows, path.name
    for j, name in enumerate(header):
        column = columns[name]
        assert len(column) == len(rows), (path.name, name)
        cells = [r[j] for r in rows]
        if column.dtype == np.float64:
            bad = [k for k, (c, v) in enumerate(zip(cells, column)) if not same_number(c, v)]
            assert not bad, (path.name, name, bad[:3])
        elif column.dtype == np.int64:
            assert [int(c) for c in cells] == list(column), (path.name, name)
        else:
            assert cells == list(column), (path.name, name)


# --- the scenario's own loop of magdamp linear ----------------------------------------------

@pytest.mark.parametrize("scenario", ["pid_force_iso.toml", "skyhook_iso_c.toml", "paper"])
def test_own_loop_equals_the_cli(tmp_path, scenario):
    path = str(CONTROL / scenario) if scenario.endswith(".toml") else scenario
    out = tmp_path / "lin"
    cli("linear", path, "--points", "60", "--at", "2.5", "--out", out)
    got = magdamp.linear(path, points=60, at=[2.5])
    assert got.own_loop == json.loads((out / "own_loop.json").read_text())
    assert got.linear_loop
    assert_columns_equal_csv(got.loop_step, out / "loop_step.csv")
    assert_columns_equal_csv(got.loop_frequency_response, out / "loop_frequency_response.csv")
    own = got.own_loop
    # What a user reads off it, as numbers.
    assert own["stable"] and own["poles"] and all(p["z_abs"] < 1 for p in own["poles"])
    step = got.time_response("road_step")
    assert step["time_s"][0] == 0.0 and "loop_body_disp_m" in step and "passive_body_disp_m" in step
    impulse = got.time_response("force_impulse")
    assert len(impulse["time_s"]) == len(step["time_s"])
    fr = got.loop_frequency_response
    assert 2.5 in list(fr["frequency_hz"]) and len(fr["frequency_hz"]) == 61
    if scenario == "paper":
        return
    m = own["margins"]
    assert m["stability_margin"]["margin"] > 0
    rms = own["stationary_rms"]
    assert rms["closed"] is not None and rms["passive"]["body_acc_m_s2"] > 0
    # The loop transfer is defined up to Nyquist and empty (NaN) above it.
    above = fr["frequency_hz"] > own["nyquist_hz"] * (1 + 1e-12)
    assert np.isnan(fr["loop_transfer_magnitude"][above]).all()
    assert np.isfinite(fr["loop_transfer_magnitude"][~above]).all()
    pd = pytest.importorskip("pandas")
    poles = pd.DataFrame(own["poles"])
    assert {"z_re", "z_im", "s_re", "s_im", "natural_frequency_hz", "damping_ratio"} <= set(poles)


def test_a_loop_without_linear_form_is_said_as_the_cli_says(tmp_path):
    sets = {"controller.kind": "scheduled", "controller.thresholds": "[0.001]",
            "controller.levels": "[0.0, 0.1]"}
    out = tmp_path / "lin"
    cli("linear", "paper", *[a for k, v in sets.items() for a in ("--set", f"{k}={v}")],
        "--points", "20", "--out", out)
    got = magdamp.linear("paper", points=20, set=sets)
    want = json.loads((out / "own_loop.json").read_text())
    assert got.own_loop == want and want["status"] == "not_linear"
    assert not got.linear_loop and got.loop_step == {} and got.loop_frequency_response == {}
    assert not (out / "loop_step.csv").exists()
    with pytest.raises(KeyError, match="no linear form"):
        got.time_response()


# --- sweeps against passive ----------------------------------------------------------------

def test_sweep_against_passive_equals_the_cli(tmp_path):
    spec = REPO / "tests/python/sweep_small.toml"
    out = tmp_path / "sweep"
    cli("sweep", spec, "--against-passive", "--out", out)
    header, rows = read_rows(out / "runs.csv")
    reductions = [h for h in header if h.startswith("reduction_pct.")]
    assert "reduction_pct.body_disp_m.rms" in reductions and len(reductions) == 16
    plan = magdamp.Sweep(spec, against_passive=True)
    assert plan.header == header
    assert plan.rows() == rows
    assert plan.rows([7, 2], threads=1) == [rows[7], rows[2]]
    cols = magdamp.sweep(spec, against_passive=True)
    assert_columns_equal_csv(cols, out / "runs.csv")
    assert cols["reduction_pct.body_disp_m.rms"].dtype == np.float64
    ok = cols["status"] == "ok"
    assert ok.any() and np.isfinite(cols["reduction_pct.body_disp_m.rms"][ok]).all()
    # Without the option there are no reduction columns, as in the CLI.
    assert not [h for h in magdamp.Sweep(spec).header if h.startswith("reduction_pct.")]


# --- hardware by geometry ------------------------------------------------------------------

WOUND = """name = "wound paper coil"
preset = "paper"
[simulation]
duration = "1 s"
[magnet]
grade = "N42"
thickness = "6 mm"
[coil.winding]
inner_diameter = "21 mm"
outer_diameter = "50 mm"
length = "20 mm"
wire = "0.30 mm"
"""

GEOMETRY_STUDY = """
[study]
name = "wound"
base = "wound.toml"
duration = "1 s"
evaluations = 12
population = 6
quick_evaluations = 6
seed = 4
verify_seeds = 2

[[road]]
name = "paper"
seeds = 1

[variables]
"magnet.static_gap" = { min = "12 mm", max = "20 mm" }
"magnet.thickness" = { min = "3 mm", max = "8 mm" }
"controller.kp" = { min = -3000, max = 0 }

[constraints]
max_mean_coil_power = "8 W"
max_temperature_rise = "60 K"

[objectives]
maximise = ["body_disp_rms", "body_acc_rms"]
"""


@pytest.fixture(scope="module")
def wound(tmp_path_factory) -> Path:
    d = tmp_path_factory.mktemp("wound")
    (d / "wound.toml").write_text(WOUND)
    (d / "study.toml").write_text(GEOMETRY_STUDY)
    return d


def test_geometry_scenario_shows_checks_and_runs_as_the_cli(wound, tmp_path):
    path = wound / "wound.toml"
    shown = cli("show", path).stdout
    assert "magnet.turns = " in shown and "coil.resistance" in shown, shown
    for given in (path, str(path), WOUND):
        assert magdamp.show(given) == shown
    assert shown.startswith(WOUND)
    assert magdamp.check(path) == "wound paper coil"
    cli("run", path, "--out", tmp_path / "a")
    want = json.loads((tmp_path / "a/summary.json").read_text())
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        got = magdamp.run(path, record=False)
        # What show prints (the resolved values as comments) runs as the file itself.
        again = magdamp.run(shown, record=False)
    assert got.summary == want
    assert again.summary == want


def test_geometry_design_equals_the_cli(wound):
    out = wound / "out"
    cli("design", wound / "study.toml", "--out", out)
    got = magdamp.design(wound / "study.toml")
    header, rows = read_rows(out / "candidates.csv")
    assert list(got.candidates) == header and len(rows) == 12
    for name in ["candidates", "pareto"]:
        path = out / f"{name}.csv"
        cols = getattr(got, name)
        h, rs = read_rows(path)
        for j, key in enumerate(h):
            for r, value in zip(rs, cols[key]):
                assert same_cell(r[j], value), (name, key, r[j], value)
    # The winding's turns and resistance follow from the geometry in every candidate.
    assert "magnet.turns" in header or any("turns" in h for h in header), header
    report = json.loads((out / "design.json").read_text())
    for key, value in got.summary.items():
        assert report[key] == value, key


# --- tuned.toml round trip -----------------------------------------------------------------

def test_tuned_file_reads_back_exactly_and_without_a_warning(tmp_path):
    """A skyhook gain tuned from 5 N*s/m stays far below the 20 N*s/m where a bare number
    reads as a unit slip ("did you mean 5 N/(mm/s)?"); tuned.toml gives it with its unit."""
    scenario = str(CONTROL / "skyhook_iso_c.toml")
    out = tmp_path / "tune"
    args = ["--seeds", "1", "--iterations", "1", "--start", "sky_damping=5",
            "--set", "simulation.duration=2s"]
    cli("tune", scenario, *args, "--out", out)
    report = json.loads((out / "tune.json").read_text())
    [(name, value, unit)] = report["tuned_values"]
    assert name == "sky_damping" and unit == "N*s/m" and value < 20, report["tuned_values"]
    tuned = (out / "tuned.toml").read_text()
    # The CLI reads it back without a warning and with the gain bit for bit.
    run = cli("run", out / "tuned.toml", "--out", tmp_path / "run")
    assert "warning" not in run.stderr, run.stderr
    cli("linear", out / "tuned.toml", "--points", "10", "--out", tmp_path / "lin")
    params = json.loads((tmp_path / "lin/own_loop.json").read_text())["parameters"]
    assert params["sky_damping"] == value
    # Python reads the same, warnings as errors.
    got = magdamp.tune(scenario, seeds=1, iterations=1, start={"sky_damping": 5.0},
                       set={"simulation.duration": "2s"})
    assert got.tuned_toml == tuned and got.values == {"sky_damping": value}
    with warnings.catch_warnings():
        warnings.simplefilter("error", magdamp.PlausibilityWarning)
        assert magdamp.check(tuned).endswith("(tuned)")
        summary = magdamp.run(tuned, record=False).summary
        lin = magdamp.linear(tuned, points=10)
    assert lin.own_loop["parameters"]["sky_damping"] == value
    assert summary == json.loads((tmp_path / "run/summary.json").read_text())
    # The tuned run is the first seed's evaluation of the search.
    assert summary["whole"]["body_acc_m_s2"]["rms"] == report["tuned"]["result"]["objective_per_seed"][0]
