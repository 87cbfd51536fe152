#!/usr/bin/env python3
"""Speed and memory of the batch engine (issue 4), every figure measured in this one run.

Prints, against their targets:

1. engine / limit loop: criterion means of ``paper_10s/engine_metrics_only`` (what a sweep worker
   runs: ``magdamp_core::simulate`` of the ``paper`` preset, metrics only) and
   ``paper_10s/limit_loop`` (the same model as one hand-written loop, no traits, no recording;
   ``crates/magdamp-batch/benches/limit.rs``). Target <= 1.3.
2. 2 threads / 1 thread: runs per second of ``magdamp sweep`` over 10-s ``paper`` runs (run phase,
   as the command reports it). Target >= 1.8.
3. 1000 runs of 10 s at 0.1 ms (1e8 RK4 steps) with ``magdamp sweep`` on all cores: wall time of
   the whole command (checking, running, writing CSV, Parquet and summary). Target < 5 s.
4. Throughput against scipy: runs per second of that 1000-run sweep against one scipy run of the
   same scenario (``scripts/bench_scipy.py``'s model, ``solve_ivp`` between 1 ms ticks).
   Target >= 1000.
5. Peak memory (VmHWM of the magdamp process) of a 100 000-run metrics-only sweep. The runs are short
   (10 ms of simulated time each, so it takes seconds, not hours): memory per run does not depend
   on its length, since no time series is kept. A 10-run sweep is shown beside it. Target < 200 MB.

    python3 scripts/bench_batch.py            # everything (a few minutes)
    python3 scripts/bench_batch.py --quick    # scipy timed over 1 s of simulated time, scaled
    python3 scripts/bench_batch.py --no-cargo # reuse criterion estimates of an earlier run

Timings on a machine shared with other work are disturbed: report them with that caveat.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

REPO = Path(__file__).resolve().parent.parent
GROUP = "paper_10s"


def target_dir() -> Path:
    return Path(os.environ.get("CARGO_TARGET_DIR", REPO / "target"))


def criterion_mean(bench: str) -> float:
    path = target_dir() / "criterion" / GROUP / bench / "new" / "estimates.json"
    if not path.is_file():
        raise SystemExit(f"bench_batch: no criterion estimates at {path}")
    with open(path) as fh:
        return json.load(fh)["mean"]["point_estimate"] * 1e-9


def cargo(*args: str) -> None:
    cmd = ["cargo", *args]
    print(f"running: {' '.join(cmd)}", flush=True)
    if subprocess.run(cmd, cwd=REPO).returncode != 0:
        raise SystemExit(f"bench_batch: `{' '.join(cmd)}` failed")


def sweep(binary: Path, spec_text: str, work: Path, name: str, threads: int | None) -> dict:
    """Runs one sweep; returns wall time, the reported run-phase time and rate, and max RSS."""
    spec = work / f"{name}.toml"
    spec.write_text(spec_text)
    out = work / name
    cmd = [str(binary), "sweep", str(spec), "--out", str(out), "--overwrite"]
    if threads is not None:
        cmd += ["--threads", str(threads)]
    t0 = time.perf_counter()
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    # Peak RSS of the magdamp process itself (VmHWM of its own address space, polled; rusage
    # would count the forked Python image before exec).
    hwm_kb = 0
    status_file = Path(f"/proc/{proc.pid}/status")
    while proc.poll() is None:
        try:
            for line in status_file.read_text().splitlines():
                if line.startswith("VmHWM:"):
                    hwm_kb = max(hwm_kb, int(line.split()[1]))
        except (OSError, ValueError):
            pass
        time.sleep(0.005)
    wall = time.perf_counter() - t0
    stdout, stderr = proc.stdout.read(), proc.stderr.read()
    if proc.returncode != 0:
        raise SystemExit(f"bench_batch: {' '.join(cmd)} failed:\n{stderr}")
    m = re.search(r"(\d+) runs, .* in ([0-9.]+) s on (\d+) threads", stdout)
    if not m:
        raise SystemExit(f"bench_batch: unexpected sweep output: {stdout}")
    runs, run_s, used = int(m.group(1)), float(m.group(2)), int(m.group(3))
    return {"wall": wall, "run_s": run_s, "runs": runs, "threads": used,
            "rate": runs / max(run_s, 1e-9), "rss_mb": hwm_kb / 1024.0, "line": stdout.strip()}


def paper_sweep(seeds: int, duration: str = "10 s", points: int = 1) -> str:
    axis = f"{{ from = 100, to = {100 + points - 1}, points = {points} }}" if points > 1 else "[100]"
    return (f'base = "paper"\nseeds = {seeds}\n[set]\nsimulation.duration = "{duration}"\n'
            f"[axes]\nmagnet.turns = {axis}\n")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="scipy over 1 s of simulated time, scaled by 10")
    ap.add_argument("--no-cargo", action="store_true", help="reuse earlier criterion estimates")
    ap.add_argument("--one-thread-runs", type=int, default=300, help="runs of the 1-thread sweep")
    args = ap.parse_args(argv)

    if not args.no_cargo:
        cargo("build", "--release", "-p", "magdamp-cli")
        cargo("bench", "-p", "magdamp-batch", "--bench", "limit", "--", "--noplot")
    binary = target_dir() / "release" / "magdamp"
    engine, limit = criterion_mean("engine_metrics_only"), criterion_mean("limit_loop")
    cores = os.cpu_count() or 1

    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        print("timing sweeps ...", flush=True)
        one = sweep(binary, paper_sweep(args.one_thread_runs), work, "one", 1)
        two = sweep(binary, paper_sweep(args.one_thread_runs), work, "two", 2)
        thousand = sweep(binary, paper_sweep(1000), work, "thousand", None)
        print("memory of a 100 000-run sweep (10 ms runs) ...", flush=True)
        small = sweep(binary, paper_sweep(10, "10 ms"), work, "ten", None)
        big = sweep(binary, paper_sweep(100, "10 ms", points=1000), work, "hundred_k", None)
        assert big["runs"] == 100_000, big

    import bench_scipy  # the scipy peer of the core issue, reused as is (numpy loads here)

    sim = 1.0 if args.quick else bench_scipy.PAPER_DURATION
    print(f"timing the scipy peer over {sim:g} s of simulated time ...", flush=True)
    scipy_best, _ = bench_scipy.time_scipy(sim, repeats=1, seed=1)
    scipy_run = scipy_best * bench_scipy.PAPER_DURATION / sim

    thousand_rate = thousand["runs"] / thousand["wall"]
    rows = [
        ("engine / limit loop, one 10-s paper run", f"{engine / limit:.3f}x",
         f"{engine * 1e3:.2f} ms / {limit * 1e3:.2f} ms", "<= 1.3x", engine / limit <= 1.3),
        ("2 threads / 1 thread, sweep throughput", f"{two['rate'] / one['rate']:.3f}x",
         f"{two['rate']:.1f} / {one['rate']:.1f} runs/s", ">= 1.8x", two["rate"] / one["rate"] >= 1.8),
        (f"1000 runs of 10 s at 0.1 ms ({thousand['threads']} threads), wall", f"{thousand['wall']:.2f} s",
         f"run phase {thousand['run_s']:.2f} s", "< 5 s", thousand["wall"] < 5.0),
        ("sweep throughput / scipy", f"{thousand_rate * scipy_run:.0f}x",
         f"{thousand_rate:.1f} runs/s vs 1/{scipy_run:.2f} s", ">= 1000x", thousand_rate * scipy_run >= 1000),
        ("peak RSS, 100 000-run sweep (10 ms runs)", f"{big['rss_mb']:.1f} MB",
         f"10-run sweep: {small['rss_mb']:.1f} MB", "< 200 MB", big["rss_mb"] < 200),
    ]
    print(f"\nmachine: {cores} cores; load average {os.getloadavg()[0]:.2f} at the end "
          "(other work disturbs the timings)")
    print(f"{'measure':<52} {'value':>10}  {'detail':<36} {'target':<9} ok")
    for name, value, detail, target, ok in rows:
        print(f"{name:<52} {value:>10}  {detail:<36} {target:<9} {'yes' if ok else 'NO'}")
    if args.quick:
        print("(scipy timed over 1 s of simulated time and scaled by 10: --quick)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
