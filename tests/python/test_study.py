"""The study functions of the `magdamp` Python package against the CLI: `magdamp.compare`,
`magdamp.tune` and `magdamp.design` give the numbers of `magdamp compare`, `magdamp tune` and
`magdamp design` (they run through the same study library)."""

from __future__ import annotations

import csv
import json
import os
import subprocess
from pathlib import Path

import pytest

import magdamp

REPO = Path(__file__).resolve().parents[2]
BIN = Path(os.environ.get("MAGDAMP_BIN", REPO / "target/release/magdamp"))

STUDY = """
[study]
name = "tiny"
base = "paper"
duration = "2 s"
evaluations = 16
population = 8
quick_evaluations = 8
seed = 3
verify_seeds = 2

[[road]]
name = "paper"
seeds = 2

[variables]
"magnet.static_gap" = { min = "10 mm", max = "20 mm" }
"controller.kp" = { min = -3000, max = 0 }
"coil.resistance" = { values = ["20 ohm", "95 ohm"] }

[constraints]
max_mean_coil_power = "8 W"

[objectives]
maximise = ["body_disp_rms", "body_acc_rms"]
"""


def cli(*args: str) -> subprocess.CompletedProcess:
    proc = subprocess.run([str(BIN), *args], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    return proc


def test_compare_equals_the_cli(tmp_path):
    cli("compare", "paper", "--out", str(tmp_path / "cmp"))
    want = json.loads((tmp_path / "cmp/comparison.json").read_text())
    assert magdamp.compare("paper") == want
    over = magdamp.compare("paper", seeds=[1, 2, 3])
    rms = next(m for m in over["metrics"] if m["key"] == "body_disp_rms")
    assert rms["reduction_percent"][0] == want["reduction_percent"]["whole"]["body_disp_m"]["rms"]
    assert rms["reduction_stats"]["n"] == 3


def test_tune_equals_the_cli(tmp_path):
    scenario = str(REPO / "tests/control/skyhook_iso_c.toml")
    cli("tune", scenario, "--seeds", "2", "--iterations", "4", "--start", "sky_damping=100",
        "--out", str(tmp_path / "tune"))
    want = json.loads((tmp_path / "tune/tune.json").read_text())
    got = magdamp.tune(scenario, seeds=2, iterations=4, start={"sky_damping": 100.0})
    assert got == want


def test_design_equals_the_cli(tmp_path):
    study = tmp_path / "study.toml"
    study.write_text(STUDY)
    cli("design", str(study), "--out", str(tmp_path / "d"))
    with open(tmp_path / "d/candidates.csv") as fh:
        rows = list(csv.DictReader(fh))
    got = magdamp.design(str(study))
    assert len(got["candidates"]) == len(rows) == 16
    for row, c in zip(rows, got["candidates"]):
        assert int(row["candidate"]) == c["candidate"]
        assert (row["feasible"] == "true") == c["feasible"]
        for key, value in c["objectives"]:
            cell = row[f"{key}_reduction_pct"]
            assert (value is None and cell == "") or float(cell) == value
    with open(tmp_path / "d/pareto.csv") as fh:
        assert [int(r["candidate"]) for r in csv.DictReader(fh)] == got["pareto"]


def test_bad_study_raises_scenario_error(tmp_path):
    study = tmp_path / "study.toml"
    study.write_text(STUDY.replace('"magnet.static_gap"', '"magnet.static_gapp"'))
    with pytest.raises(magdamp.ScenarioError, match="magnet.static_gapp"):
        magdamp.design(str(study))
