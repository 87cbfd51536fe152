#!/usr/bin/env python3
"""Speed of the engine against a hand-written C loop of the same model, every ratio in one run.

The case (``scripts/bench_engine_case.toml``): the paper's quarter car with the hybrid magnet,
voltage-mode PID on the body displacement, 4 mm 1.5 Hz sine road, 10 s at 0.1 ms RK4 (100 000
steps), control and rows every 1 ms. ``scripts/bench_engine_limit.c`` is that case written as one
plain C loop (state in locals, metrics of every row: whole-run and 2 s window statistics, power,
ISO 2631 Wk RMS and VDV). It is compiled with ``gcc -O2 -ffp-contract=off`` (no fast-math, no FMA
contraction) and reads the very SI values the engine runs (``engine params``); before anything is
timed its metrics are compared with the engine's and must agree to 1e-12 (relative).

Then, in each of ``--repeats`` rounds, every measurement is taken once, in turn (interleaved, so a
burst of load from other work hits all of them alike), and the minimum and median over the rounds
are printed:

1. C loop: CPU time per RK4 step of one run (the CPU time of a process doing 7 runs less that of
   one doing 1, over 6: start-up cancels, and time the process spends preempted does not count);
2. engine, metrics only: ``magdamp_core::simulate(&case, &mut ())``, measured the same way
   (``crates/magdamp-scenario/benches/engine.rs``);
3. ``magdamp run --no-figure`` of the case with rows every 10 ms and every 1 ms: CPU time (user +
   system) of the whole process per step (reading the scenario, simulating, writing
   ``timeseries.csv`` and ``summary.json``); and, for what the figure costs, ``magdamp run`` with its
   figure (``timeseries.svg`` and ``.png``) at 10 ms rows. Under each of the two runs, its floor:
   the C loop's time, plus the CPU time of a C program that starts, writes files of the same
   sizes the same way (64 KiB writes, fsync, rename: ``scripts/bench_write_floor.c``) and exits,
   plus the time zmij alone takes to format the run's numbers (``engine format``: the text not
   even copied). No program that steps like the C loop, formats as fast as zmij and writes that
   CSV as durably can spend less, so a target below its floor cannot be met;
4. ``magdamp sweep`` of ``--runs`` 10-s variants of the case (``controller.kp`` axis) on one thread:
   CPU time of the whole process per run-step, against the C loop's; the run-phase throughput
   (runs per second of wall time, as the command reports it) on two threads over one; and the
   CPU time of the two-thread sweep over the one-thread sweep's (1.00: the second thread adds no
   work, so its wall-time gain is bounded only by the cores other work leaves free);
5. 1000 runs of 10 s on all cores (wall time of the whole command);
6. a 100 000-run sweep of 10-ms runs: wall time and peak memory (VmHWM of the magdamp process).

    python3 scripts/bench_engine.py              # build, check, 5 interleaved rounds
    python3 scripts/bench_engine.py --repeats 9 --runs 200
    python3 scripts/bench_engine.py --no-build   # reuse the built binaries

`magdamp sweep` steps its runs in SIMD lanes (``magdamp_core::lanes``), so (4) is the SIMD engine's
throughput per core against the scalar C loop; the instruction set it chose is printed.

The machine this runs on may be shared: the figures are minima and medians of interleaved rounds
and `uptime` is printed at the start and the end.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import re
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
SCRIPTS = REPO / "scripts"
CASE = SCRIPTS / "bench_engine_case.toml"
LIMIT_C = SCRIPTS / "bench_engine_limit.c"
WRITE_FLOOR_C = SCRIPTS / "bench_write_floor.c"
CFLAGS = ["-O2", "-ffp-contract=off", "-fno-fast-math"]
TOLERANCE = 1e-12


def target_dir() -> Path:
    return Path(os.environ.get("CARGO_TARGET_DIR", REPO / "target"))


def fail(message: str) -> "NoReturn":  # noqa: F821
    raise SystemExit(f"bench_engine: {message}")


def check_output(cmd: list[str], stdin: str | None = None) -> str:
    proc = subprocess.run(cmd, input=stdin, capture_output=True, text=True)
    if proc.returncode != 0:
        fail(f"`{' '.join(cmd)}` failed:\n{proc.stderr}")
    return proc.stdout


def build_engine_bench() -> Path:
    cmd = ["cargo", "bench", "-p", "magdamp-scenario", "--bench", "engine", "--no-run",
           "--message-format=json"]
    print(f"running: {' '.join(cmd)}", flush=True)
    proc = subprocess.run(cmd, cwd=REPO, capture_output=True, text=True)
    if proc.returncode != 0:
        fail(f"`{' '.join(cmd)}` failed:\n{proc.stderr}")
    for line in proc.stdout.splitlines():
        try:
            msg = json.loads(line)
        except json.JSONDecodeError:
            continue
        if msg.get("reason") == "compiler-artifact" and msg.get("target", {}).get("name") == "engine" \
                and msg.get("executable"):
            return Path(msg["executable"])
    fail("cargo did not name the engine bench executable")


def find_engine_bench() -> Path:
    found = sorted((target_dir() / "release" / "deps").glob("engine-*"),
                   key=lambda p: p.stat().st_mtime)
    found = [p for p in found if os.access(p, os.X_OK) and p.suffix == ""]
    if not found:
        fail("no engine bench binary; run without --no-build")
    return found[-1]


def flatten(prefix: str, value, out: dict) -> None:
    if isinstance(value, dict):
        for k, v in value.items():
            flatten(f"{prefix}.{k}" if prefix else k, v, out)
    elif isinstance(value, list):
        for i, v in enumerate(value):
            flatten(f"{prefix}[{i}]", v, out)
    elif isinstance(value, (int, float)) and not isinstance(value, bool):
        out[prefix] = float(value)


def compare_metrics(engine: dict, limit: dict) -> float:
    """Largest relative difference over every metric the C loop reports; fails beyond TOLERANCE."""
    summary = engine["summary"]
    mine = {k: limit[k] for k in ("whole", "windows", "power_w", "comfort")}
    theirs = {
        "whole": {q: {s: summary["whole"][q][s] for s in ("rms", "peak", "trough")}
                  for q in summary["whole"]},
        "windows": [{q: w[q] for q in ("body_disp_m", "body_acc_m_s2")} for w in summary["windows"]],
        "power_w": summary["power_w"],
        "comfort": summary["comfort"],
    }
    a, b = {}, {}
    flatten("", mine, a)
    flatten("", theirs, b)
    if set(a) != set(b):
        fail(f"metric names differ: {sorted(set(a) ^ set(b))}")
    worst, where = 0.0, ""
    for key in a:
        scale = max(abs(a[key]), abs(b[key]), 1e-300)
        rel = abs(a[key] - b[key]) / scale
        if rel > worst:
            worst, where = rel, key
    if worst > TOLERANCE:
        fail(f"the C loop differs from the engine by {worst:.3g} (relative) at {where}: "
             f"C {a[where]!r}, engine {b[where]!r}")
    return worst


def timed_process(cmd: list[str], poll_memory: bool = False) -> dict:
    """Runs `cmd`; returns its wall time, stdout and (if polled) peak RSS."""
    t0 = time.perf_counter()
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    hwm_kb = 0
    status = Path(f"/proc/{proc.pid}/status")
    if poll_memory:
        while proc.poll() is None:
            try:
                for line in status.read_text().splitlines():
                    if line.startswith("VmHWM:"):
                        hwm_kb = max(hwm_kb, int(line.split()[1]))
            except (OSError, ValueError):
                pass
            time.sleep(0.005)
    stdout, stderr = proc.communicate()
    wall = time.perf_counter() - t0
    if proc.returncode != 0:
        fail(f"`{' '.join(cmd)}` failed:\n{stderr}")
    return {"wall": wall, "stdout": stdout, "rss_mb": hwm_kb / 1024.0}


def uptime() -> str:
    """`uptime` as it prints (the load average of the shared machine)."""
    proc = subprocess.run(["uptime"], capture_output=True, text=True)
    return proc.stdout.strip() if proc.returncode == 0 else f"load average {os.getloadavg()}"


def child_cpu() -> float:
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def process_cpu(cmd: list[str]) -> float:
    """CPU seconds (user + system) of one process; one child runs at a time, so the growth of the
    children's times is this one's."""
    before = child_cpu()
    timed_process(cmd)
    return child_cpu() - before


def run_process(binary: Path, scenario: Path, out: Path, figure: bool = False) -> float:
    """CPU seconds of one `magdamp run` (`--no-figure` unless `figure`) into a new `out`."""
    if out.exists():
        shutil.rmtree(out)
    cmd = [str(binary), "run", str(scenario), "--out", str(out)]
    if not figure:
        cmd.append("--no-figure")
    return process_cpu(cmd)


SWEEP_LINE = re.compile(r"(\d+) runs, .* in ([0-9.]+) s on (\d+) threads")


def sweep(binary: Path, spec: Path, out: Path, threads: int | None, memory: bool = False) -> dict:
    cmd = [str(binary), "sweep", str(spec), "--out", str(out), "--overwrite"]
    if threads is not None:
        cmd += ["--threads", str(threads)]
    before = child_cpu()
    r = timed_process(cmd, poll_memory=memory)
    r["cpu"] = child_cpu() - before
    m = SWEEP_LINE.search(r["stdout"])
    if not m:
        fail(f"unexpected sweep output: {r['stdout']}")
    r.update(runs=int(m.group(1)), run_s=float(m.group(2)), threads=int(m.group(3)))
    return r


def sweep_spec(base: str, duration: str, points: int, seeds: int = 1) -> str:
    axis = f"{{ from = -47500, to = {-47500 + points - 1}, points = {points} }}"
    return (f'base = "{base}"\nseeds = {seeds}\n[set]\nsimulation.duration = "{duration}"\n'
            f"[axes]\ncontroller.kp = {axis}\n")


def stats(values: list[float]) -> tuple[float, float]:
    return min(values), statistics.median(values)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeats", type=int, default=5, help="interleaved rounds (default 5)")
    ap.add_argument("--runs", type=int, default=100,
                    help="10-s runs of the one- and two-thread sweeps (default 100)")
    ap.add_argument("--no-build", action="store_true", help="reuse the built binaries")
    args = ap.parse_args(argv)
    if args.repeats < 1 or args.runs < 2:
        fail("--repeats must be >= 1 and --runs >= 2")

    load_start = uptime()
    if args.no_build:
        engine_bin = find_engine_bench()
    else:
        cmd = ["cargo", "build", "--release", "-p", "magdamp-cli"]
        print(f"running: {' '.join(cmd)}", flush=True)
        if subprocess.run(cmd, cwd=REPO).returncode != 0:
            fail(f"`{' '.join(cmd)}` failed")
        engine_bin = build_engine_bench()
    magdamp = target_dir() / "release" / "magdamp"
    if shutil.which("gcc") is None:
        fail("gcc is needed for the C limit loop")

    with tempfile.TemporaryDirectory(prefix="bench_engine_") as tmp:
        work = Path(tmp)
        limit_bin = work / "limit"
        check_output(["gcc", *CFLAGS, "-o", str(limit_bin), str(LIMIT_C), "-lm"])
        write_floor_bin = work / "write_floor"
        check_output(["gcc", *CFLAGS, "-o", str(write_floor_bin), str(WRITE_FLOOR_C)])
        empty_c = work / "empty.c"
        empty_c.write_text("int main(void) { return 0; }\n")
        empty_bin = work / "empty"
        check_output(["gcc", *CFLAGS, "-o", str(empty_bin), str(empty_c)])
        gcc_version = check_output(["gcc", "-dumpfullversion"]).strip()
        params = check_output([str(engine_bin), "params", str(CASE)])
        step = float(re.search(r"^step (\S+)$", params, re.M).group(1))
        duration = float(re.search(r"^duration (\S+)$", params, re.M).group(1))
        steps = round(duration / step)

        def c_loop(repeats: int) -> dict:
            return json.loads(check_output([str(limit_bin), str(repeats)], stdin=params))

        def engine(repeats: int) -> dict:
            return json.loads(check_output([str(engine_bin), "time", str(CASE), str(repeats)]))

        def cpu_per_step(run) -> float:
            """CPU ns per step of one run: (CPU of a 7-run process - CPU of a 1-run process) / 6,
            so start-up (reading the scenario) cancels and other work's preemption does not count."""
            t0 = child_cpu()
            run(1)
            t1 = child_cpu()
            run(7)
            t2 = child_cpu()
            return ((t2 - t1) - (t1 - t0)) / 6 * 1e9 / steps

        worst = compare_metrics(engine(1), c_loop(1))
        print(f"C loop and engine agree: largest relative difference {worst:.3g} over every metric")

        case_text = CASE.read_text()
        case_1ms = work / "case_1ms.toml"
        case_1ms.write_text(case_text)
        case_10ms = work / "case_10ms.toml"
        case_10ms.write_text(case_text + '\n[simulation]\noutput_step = "10 ms"\n')
        spec_runs = work / "runs.toml"
        spec_runs.write_text(sweep_spec(case_1ms.name, "10 s", args.runs))
        spec_1000 = work / "thousand.toml"
        spec_1000.write_text(sweep_spec(case_1ms.name, "10 s", 1000))
        spec_100k = work / "hundred_k.toml"
        spec_100k.write_text(sweep_spec(case_1ms.name, "10 ms", 1000, seeds=100))

        # The floor of each process measure: what a program that steps like the C loop and writes
        # the same files must spend besides. One run of each row grid gives the files: their
        # sizes for the durable write, their numbers for the formatting.
        outputs = {}
        for grid, case in (("10", case_10ms), ("1", case_1ms)):
            run_process(magdamp, case, work / f"run{grid}")
            rows_csv = work / f"rows{grid}.csv"
            shutil.copy(work / f"run{grid}" / "timeseries.csv", rows_csv)
            sizes = [str(n) for f in ("timeseries.csv", "summary.json")
                     for n in (f, (work / f"run{grid}" / f).stat().st_size)]
            outputs[grid] = (rows_csv, sizes)

        def floor_parts(grid: str) -> tuple[float, float]:
            """(start-up and durable write of the grid's files, formatting its numbers), ns/step."""
            rows_csv, sizes = outputs[grid]
            out = work / f"floor{grid}"
            if out.exists():
                shutil.rmtree(out)
            write = process_cpu([str(write_floor_bin), str(out), *sizes]) * 1e9 / steps
            fmt = cpu_per_step(lambda r: check_output([str(engine_bin), "format", str(rows_csv), str(r)]))
            return write, fmt

        m: dict[str, list[float]] = {k: [] for k in (
            "c", "engine", "run10", "run1", "run10fig", "one", "one_rate", "two_rate", "two_cpu", "thousand", "big_wall",
            "big_rss", "empty", "write10", "fmt10", "floor10", "write1", "fmt1", "floor1")}
        for rep in range(args.repeats):
            print(f"round {rep + 1}/{args.repeats} ...", flush=True)
            m["c"].append(cpu_per_step(c_loop))
            m["engine"].append(cpu_per_step(engine))
            m["run10"].append(run_process(magdamp, case_10ms, work / "run10") * 1e9 / steps)
            m["run1"].append(run_process(magdamp, case_1ms, work / "run1") * 1e9 / steps)
            m["empty"].append(process_cpu([str(empty_bin)]) * 1e9 / steps)
            for grid in ("10", "1"):
                write, fmt = floor_parts(grid)
                m[f"write{grid}"].append(write)
                m[f"fmt{grid}"].append(fmt)
                m[f"floor{grid}"].append(m["c"][-1] + write + fmt)
            m["run10fig"].append(run_process(magdamp, case_10ms, work / "run10fig", figure=True) * 1e9 / steps)
            one = sweep(magdamp, spec_runs, work / "one", 1)
            m["one"].append(one["cpu"] * 1e9 / (one["runs"] * steps))
            m["one_rate"].append(one["runs"] / one["run_s"])
            two = sweep(magdamp, spec_runs, work / "two", 2)
            m["two_rate"].append(two["runs"] / two["run_s"])
            m["two_cpu"].append(two["cpu"] / one["cpu"])
            thousand = sweep(magdamp, spec_1000, work / "thousand", None)
            m["thousand"].append(thousand["wall"])
            big = sweep(magdamp, spec_100k, work / "big", None, memory=True)
            if big["runs"] != 100_000:
                fail(f"the big sweep ran {big['runs']} runs")
            m["big_wall"].append(big["wall"])
            m["big_rss"].append(big["rss_mb"])
            threads_all = thousand["threads"]

    c_min, c_med = stats(m["c"])
    rows = []

    def ratio_row(name: str, key: str, target: float | None) -> None:
        lo, med = stats(m[key])
        # the ratio of minima and the ratio of medians
        r_min, r_med = lo / c_min, med / c_med
        if target is None:
            rows.append((name, f"{r_min:.2f}x", f"{r_med:.2f}x", f"{lo:.1f} / {med:.1f} ns/step", "", ""))
            return
        rows.append((name, f"{r_min:.2f}x", f"{r_med:.2f}x", f"{lo:.1f} / {med:.1f} ns/step",
                     f"<= {target}x", r_min <= target))

    ratio_row("engine metrics-only / C loop", "engine", 1.1)
    ratio_row("magdamp run, 10 ms rows (CPU) / C loop", "run10", 1.3)
    ratio_row("  its floor / C loop", "floor10", None)
    ratio_row("magdamp run, 1 ms rows (CPU) / C loop", "run1", 1.6)
    ratio_row("  its floor / C loop", "floor1", None)
    ratio_row("  the same, 10 ms rows, with its figure", "run10fig", None)
    # Throughput per core: C run-steps per second over the sweep's, inverted so that higher is better.
    one_min, one_med = stats(m["one"])
    rows.append((f"SIMD sweep, 1 thread ({args.runs} runs, CPU): C / sweep", f"{c_min / one_min:.2f}x",
                 f"{c_med / one_med:.2f}x", f"{one_min:.1f} / {one_med:.1f} ns/run-step",
                 ">= 4x", c_min / one_min >= 4))
    speedup = [t / o for o, t in zip(m["one_rate"], m["two_rate"])]
    s_max, s_med = max(speedup), statistics.median(speedup)
    rows.append(("two threads / one, run-phase throughput", f"{s_max:.2f}x", f"{s_med:.2f}x",
                 "best round / median round", ">= 1.8x", s_max >= 1.8))
    # CPU time of the whole two-thread sweep over the one-thread sweep's: 1.00 means the second
    # thread costs no extra work (no contention), so its wall-time speed-up is limited only by the
    # cores other work leaves free.
    c_lo, c_med2 = stats(m["two_cpu"])
    rows.append(("two threads / one, CPU time of the same sweep", f"{c_lo:.2f}x", f"{c_med2:.2f}x",
                 "1.00x: no extra work", "", c_lo <= 1.1))
    t_min, t_med = stats(m["thousand"])
    rows.append((f"1000 runs of 10 s, {threads_all} threads, wall", f"{t_min:.2f} s", f"{t_med:.2f} s",
                 "whole command", "< 1.5 s", t_min < 1.5))
    b_min, b_med = stats(m["big_wall"])
    rows.append(("100 000 runs of 10 ms, wall", f"{b_min:.2f} s", f"{b_med:.2f} s", "whole command",
                 "< 10 s", b_min < 10))
    r_min, r_med = stats(m["big_rss"])
    rows.append(("100 000 runs of 10 ms, peak memory (VmHWM)", f"{r_min:.1f} MB", f"{r_med:.1f} MB",
                 "", "< 200 MB", max(m["big_rss"]) < 200))

    print(f"\nuptime at the start: {load_start}")
    print(f"uptime at the end:   {uptime()}")
    print(f"SIMD lanes: {check_output([str(engine_bin), 'isa']).strip()}")
    print(f"C loop: gcc {gcc_version} {' '.join(CFLAGS)}: {c_min:.1f} ns/step (min), "
          f"{c_med:.1f} (median) over {args.repeats} rounds; {steps} steps a run")
    print("floor of a run: the C loop, plus an empty C program's start-up and the same files written "
          "as durably (bench_write_floor.c), plus their numbers formatted by zmij alone (engine format); "
          "min ns/step:")
    for grid in ("10", "1"):
        print(f"  {grid:>2} ms rows: C loop {c_min:.1f} + start-up and write {min(m['write' + grid]):.1f} "
              f"(of which start-up {min(m['empty']):.1f}) + numbers {min(m['fmt' + grid]):.1f}")
    print(f"machine: {os.cpu_count()} cores; load average {os.getloadavg()[0]:.2f} at the end "
          "(other work on the machine disturbs the timings; the minimum is the least disturbed)")
    print(f"{'measure':<48} {'min':>8} {'median':>8}  {'detail':<30} {'target':<9} met")
    for name, lo, med, detail, target, ok in rows:
        verdict = "" if ok == "" else ('yes' if ok else 'NO')
        print(f"{name:<48} {lo:>8} {med:>8}  {detail:<30} {target:<9} {verdict}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
