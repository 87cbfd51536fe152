#!/usr/bin/env python3
"""Spread a `magdamp sweep` over a Dask distributed cluster.

    python examples/dask_sweep.py SWEEP.toml --out runs.csv                 # a LocalCluster here
    python examples/dask_sweep.py SWEEP.toml --scheduler tcp://host:8786    # an existing cluster

The sweep is read and checked here first (a bad key fails before any work is sent). Its runs are
cut into contiguous chunks, so that the seeds of one grid point share a worker's parsed scenario;
each Dask task runs one chunk through the `magdamp` Python package (Rust, GIL released) and
returns its rows, and the rows come back in run order: the same rows, as the same strings, as the
`runs.csv` of `magdamp sweep SWEEP.toml --out DIR`. Workers need the `magdamp` package and the
files the sweep names (its base scenario, a recorded road) at the same paths.
"""

from __future__ import annotations

import argparse
import csv
import os
import sys
from pathlib import Path


def run_chunk(spec_text: str, base_dir: str, runs: list[int]) -> list[list[str]]:
    """One Dask task: the runs.csv rows of `runs` (on one thread: Dask spreads the chunks)."""
    import magdamp

    return magdamp.Sweep(spec_text, base_dir=base_dir).rows(runs, threads=1)


def sweep_on_dask(client, spec_path: str | os.PathLike, chunks: int | None = None) -> tuple[list[str], list[list[str]]]:
    """Runs the sweep file on `client`'s cluster; returns (header, rows in run order)."""
    import magdamp

    path = Path(spec_path).resolve()
    plan = magdamp.Sweep(path)  # checks every grid point, as `magdamp sweep` does
    # Sent as text with the file's folder, so a relative `base` resolves as for the file.
    text, base_dir = path.read_text(), str(path.parent)
    n = plan.run_count
    if chunks is None:
        workers = max(1, len(client.scheduler_info().get("workers", {})))
        chunks = 4 * workers
    chunks = max(1, min(chunks, n))
    parts = [list(range(i * n // chunks, (i + 1) * n // chunks)) for i in range(chunks)]
    futures = client.map(run_chunk, [text] * chunks, [base_dir] * chunks, parts, pure=False)
    rows = [row for part in client.gather(futures) for row in part]
    return plan.header, rows


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("sweep", type=Path, help="a sweep file of `magdamp sweep`")
    ap.add_argument("--scheduler", help="address of a running Dask scheduler (default: a LocalCluster)")
    ap.add_argument("--workers", type=int, default=2, help="LocalCluster worker processes (default 2)")
    ap.add_argument("--chunks", type=int, help="tasks to cut the sweep into (default 4 per worker)")
    ap.add_argument("--out", type=Path, help="write the rows as runs.csv here (default: stdout)")
    args = ap.parse_args(argv)

    from dask.distributed import Client, LocalCluster

    if args.scheduler:
        client = Client(args.scheduler)
        cluster = None
    else:
        cluster = LocalCluster(n_workers=args.workers, threads_per_worker=1, processes=True,
                               dashboard_address=None)
        client = Client(cluster)
    try:
        header, rows = sweep_on_dask(client, args.sweep, args.chunks)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    out = open(args.out, "w", newline="") if args.out else sys.stdout
    try:
        writer = csv.writer(out, lineterminator="\n")
        writer.writerow(header)
        writer.writerows(rows)
    finally:
        if args.out:
            out.close()
    print(f"{len(rows)} runs", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
