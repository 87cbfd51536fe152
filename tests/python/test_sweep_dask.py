"""Sweeps from Python and over Dask, against `magdamp sweep` (pytest; `.ci/run`).

- `magdamp.Sweep(...).rows()` are the rows of the CLI's runs.csv, string for string, for any
  subset of runs in any order and any thread count; `magdamp.sweep()` gives them typed;
- the Dask example (examples/dask_sweep.py) on a LocalCluster gives the same rows;
- a bad sweep raises magdamp.ScenarioError with the CLI's message.
"""

from __future__ import annotations

import csv
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import magdamp

REPO = Path(__file__).resolve().parents[2]
BIN = Path(os.environ.get("MAGDAMP_BIN", REPO / "target/release/magdamp"))
SPEC = REPO / "tests/python/sweep_small.toml"
sys.path.insert(0, str(REPO / "examples"))
import dask_sweep  # noqa: E402


@pytest.fixture(scope="module")
def cli_rows(tmp_path_factory) -> tuple[list[str], list[list[str]]]:
    out = tmp_path_factory.mktemp("sweep")
    proc = subprocess.run([str(BIN), "sweep", str(SPEC), "--out", str(out)], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    with open(out / "runs.csv", newline="") as fh:
        rows = list(csv.reader(fh))
    return rows[0], rows[1:]


def test_rows_equal_the_cli(cli_rows):
    header, rows = cli_rows
    plan = magdamp.Sweep(SPEC)
    assert plan.header == header
    assert plan.run_count == len(rows) == 12
    assert plan.rows() == rows
    assert any(r[header.index("status")] == "error" for r in rows), "the unstable corner is an error row"
    # Any subset, in any order, on one thread.
    picked = [11, 0, 5, 6]
    assert plan.rows(picked, threads=1) == [rows[i] for i in picked]


def test_typed_columns_for_pandas(cli_rows):
    header, rows = cli_rows
    cols = magdamp.sweep(SPEC)
    assert list(cols) == header
    assert cols["run"].dtype == np.int64 and list(cols["run"]) == list(range(12))
    j = header.index("body_disp_m.rms")
    want = np.array([float(r[j]) if r[j] else np.nan for r in rows])
    assert np.array_equal(cols["body_disp_m.rms"], want, equal_nan=True)
    pd = pytest.importorskip("pandas")
    df = pd.DataFrame(cols)
    assert len(df) == 12 and df["status"].tolist() == [r[header.index("status")] for r in rows]


def test_bad_sweep_raises_the_cli_message(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text('base = "paper"\n[axes]\nmagnet.turnz = [100, 200]\n')
    proc = subprocess.run([str(BIN), "sweep", str(bad), "--out", str(tmp_path / "out")],
                          capture_output=True, text=True)
    assert proc.returncode == 2
    with pytest.raises(magdamp.ScenarioError) as excinfo:
        magdamp.Sweep(bad)
    assert str(excinfo.value) == proc.stderr.strip().removeprefix("magdamp: error: ")
    assert "magnet.turnz" in str(excinfo.value)


def test_dask_local_cluster_gives_the_cli_rows(cli_rows):
    from dask.distributed import Client, LocalCluster

    header, rows = cli_rows
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        with Client(cluster) as client:
            got_header, got_rows = dask_sweep.sweep_on_dask(client, SPEC, chunks=5)
    assert got_header == header
    assert got_rows == rows
