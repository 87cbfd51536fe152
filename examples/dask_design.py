#!/usr/bin/env python3
"""Spread a `magdamp design` study's candidate evaluations over a Dask distributed cluster.

    python examples/dask_design.py STUDY.toml --out DIR                      # a LocalCluster here
    python examples/dask_design.py STUDY.toml --scheduler tcp://host:8786 --out DIR
    python examples/dask_design.py STUDY.toml --quick --out DIR             # the study's quick size

The study is read and checked here first (a bad key fails before any work is sent). The search
(Latin hypercube, then NSGA-II generations) runs here; each generation's candidates go to the
cluster, one Dask task per candidate, and each task evaluates its candidate with the `magdamp`
package (every road and seed beside its passive twin, in Rust with the GIL released) and sends
back the outcome as exact text. The results are therefore those of `magdamp design STUDY.toml`
on one machine, bit for bit: DIR/candidates.csv and DIR/pareto.csv hold the same cells and
DIR/design.json the same study answer (without the CLI's timing fields). Workers need the
`magdamp` package and the files the study names (a base scenario file, a recorded road) at the
same paths. There is no journal: a killed study starts again (`magdamp design --resume` keeps one).
"""

from __future__ import annotations

import argparse
import csv
import functools
import json
import sys
import time
from pathlib import Path


@functools.lru_cache(maxsize=4)
def _study(text: str, base_dir: str):
    """The study, read once per worker process and kept (it is checked on reading)."""
    import magdamp

    return magdamp.Design(text, base_dir=base_dir)


def evaluate(text: str, base_dir: str, x: list[float]) -> str:
    """One Dask task: the outcome of the candidate at unit-cube coordinates `x`."""
    return _study(text, base_dir).evaluate(x)


def design_on_dask(client, study_path, *, evaluations: int | None = None, quick: bool = False,
                   verify: bool = True):
    """Runs the study file on `client`'s cluster; returns the `magdamp.DesignResult` (the same
    as `magdamp.design(study_path)` on this machine)."""
    import magdamp

    path = Path(study_path).resolve()
    text, base_dir = path.read_text(), str(path.parent)
    study = magdamp.Design(text, base_dir=base_dir)  # every key checked, as `magdamp design` does

    def on_cluster(xs: list[list[float]]) -> list[str]:
        n = len(xs)
        futures = client.map(evaluate, [text] * n, [base_dir] * n, xs, pure=False)
        return client.gather(futures)

    return study.run(evaluations=evaluations, quick=quick, verify=verify, map=on_cluster)


def write(result, header: list[str], out: Path) -> None:
    """DIR/candidates.csv, DIR/pareto.csv and DIR/design.json."""
    out.mkdir(parents=True, exist_ok=True)
    for name, cols in [("candidates.csv", result.candidates), ("pareto.csv", result.pareto)]:
        n = len(cols[header[0]])
        with open(out / name, "w", newline="") as fh:
            w = csv.writer(fh, lineterminator="\n")
            w.writerow(header)
            for i in range(n):
                w.writerow([_cell(cols[h][i]) for h in header])
    (out / "design.json").write_text(json.dumps(result.summary, indent=2) + "\n")


def _cell(v) -> str:
    """A cell as magdamp writes it (true/false, an empty cell for NaN)."""
    import math

    import numpy as np

    if isinstance(v, (bool, np.bool_)):
        return "true" if v else "false"
    if isinstance(v, (float, np.floating)):
        return "" if math.isnan(v) else repr(float(v))
    return str(v)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("study", type=Path, help="a design-study file of `magdamp design`")
    ap.add_argument("--out", type=Path, required=True, help="output folder")
    ap.add_argument("--scheduler", help="address of a running Dask scheduler (default: a LocalCluster)")
    ap.add_argument("--workers", type=int, default=2, help="LocalCluster worker processes (default 2)")
    ap.add_argument("--quick", action="store_true", help="the study's quick size")
    ap.add_argument("--evaluations", type=int, help="candidates instead of the study's size")
    args = ap.parse_args(argv)

    import magdamp
    from dask.distributed import Client, LocalCluster

    try:
        study = magdamp.Design(args.study)
    except magdamp.ScenarioError as e:
        print(f"dask_design: error: {e}", file=sys.stderr)
        return 2
    if args.scheduler:
        client, cluster = Client(args.scheduler), None
    else:
        cluster = LocalCluster(n_workers=args.workers, threads_per_worker=1, processes=True,
                               dashboard_address=None)
        client = Client(cluster)
    try:
        start = time.perf_counter()
        result = design_on_dask(client, args.study, evaluations=args.evaluations, quick=args.quick)
        elapsed = time.perf_counter() - start
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    write(result, study.header, args.out)
    n = len(result.candidates["candidate"])
    print(f"{study.name}: {n} candidates, {int(result.candidates['feasible'].sum())} feasible, "
          f"{len(result.pareto['candidate'])} on the Pareto front, chosen {result.chosen} "
          f"({elapsed:.1f} s, {n / elapsed:.1f} evaluations/s)", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
