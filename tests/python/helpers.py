"""What the tests that hold the Python package against the command line share: where the
repository and the `magdamp` binary are (``MAGDAMP_BIN`` overrides the release build), running
the binary, and reading its CSV files. The CLI writes every float in its shortest round-trip
form, so a cell equal to a parsed value means bit-identical."""

from __future__ import annotations

import csv
import math
import os
import subprocess
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[2]
BIN = Path(os.environ.get("MAGDAMP_BIN", REPO / "target/release/magdamp"))


def cli(*args) -> subprocess.CompletedProcess:
    """Runs ``magdamp ARGS`` (paths or strings); it must succeed."""
    proc = subprocess.run([str(BIN), *map(str, args)], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    return proc


def read_csv(path: Path) -> list[dict[str, str]]:
    """A CSV file as rows of column -> cell."""
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def read_rows(path: Path) -> tuple[list[str], list[list[str]]]:
    """A CSV file as its header and rows of cells."""
    with open(path, newline="") as fh:
        rows = list(csv.reader(fh))
    return rows[0], rows[1:]


def same_number(cell: str, value) -> bool:
    """A number cell holds exactly ``value`` (an empty cell: NaN)."""
    if cell == "":
        return isinstance(value, float) and math.isnan(value)
    return float(cell) == value


def same_cell(cell: str, value) -> bool:
    """A cell of the CLI's CSV holds exactly ``value``, an entry of a typed column (bool,
    float, int or str)."""
    if isinstance(value, (bool, np.bool_)):
        return cell == ("true" if value else "false")
    if isinstance(value, (float, np.floating)):
        return same_number(cell, float(value))
    if isinstance(value, (int, np.integer)):
        return int(cell) == value
    return cell == value
