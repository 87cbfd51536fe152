#!/usr/bin/env python3
"""Where the CPU time of one `magdamp run` process goes: start-up, reading the scenario, writing
the files, the rows.

Times, interleaved round by round, the CPU time (user + system, from the children's rusage) of
whole processes: an empty C program (what any process costs here), a C program that writes files
of the sizes each run below writes, the way it writes them (``scripts/bench_write_floor.c``: 64 KiB
writes, fsync, rename; what writing them durably costs any program), `magdamp --version` (the
program's own start-up), and `magdamp run --no-figure` of the engine benchmark's case
(``scripts/bench_engine_case.toml``) cut to 10 ms (start-up, reading and checking the scenario,
100 steps, writing and syncing `timeseries.csv` and `summary.json`), and at its full 10 s with
rows every 10 ms and every 1 ms. Each run writes into a directory that does not exist yet (removed
between runs, untimed), as `scripts/bench_engine.py` does. Prints the minimum and the median over
the rounds, and the load (`uptime`) at the start and the end.

    python3 scripts/bench_process.py --repeats 40
    python3 scripts/bench_process.py --repeats 40 --magdamp A/magdamp --magdamp B/magdamp

With several `--magdamp`, each round times every binary in turn (a before/after comparison).
"""

from __future__ import annotations

import argparse
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
CASE = REPO / "scripts" / "bench_engine_case.toml"


def child_cpu() -> float:
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def uptime() -> str:
    proc = subprocess.run(["uptime"], capture_output=True, text=True)
    return proc.stdout.strip()


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeats", type=int, default=40, help="interleaved rounds (default 40)")
    ap.add_argument("--magdamp", type=Path, action="append",
                    help="a binary to time; may be repeated (default target/release/magdamp)")
    args = ap.parse_args(argv)
    if args.repeats < 1:
        sys.exit("--repeats must be >= 1")
    binaries = args.magdamp or [REPO / "target" / "release" / "magdamp"]
    for b in binaries:
        if not b.is_file():
            sys.exit(f"no {b}: build it first (cargo build --release)")
    if shutil.which("gcc") is None:
        sys.exit("gcc is needed for the empty C program")

    print(f"uptime at the start: {uptime()}", flush=True)
    with tempfile.TemporaryDirectory(prefix="bench_process_") as tmp:
        work = Path(tmp)
        empty = work / "empty"
        (work / "empty.c").write_text("int main(void) { return 0; }\n")
        subprocess.run(["gcc", "-O2", "-o", str(empty), str(work / "empty.c")], check=True)
        text = CASE.read_text()
        cases = {}
        for name, extra in (("10-ms", 'duration = "10 ms"'), ("10-ms-row", 'output_step = "10 ms"'),
                            ("1-ms-row", None)):
            path = work / f"case_{len(cases)}.toml"
            path.write_text(text + (f"\n[simulation]\n{extra}\n" if extra else ""))
            cases[name] = path
        out = work / "out"
        write_floor = work / "write_floor"
        subprocess.run(["gcc", "-O2", "-o", str(write_floor), str(REPO / "scripts" / "bench_write_floor.c")],
                       check=True)
        commands = [("empty C program", [str(empty)])]
        # One run of each case gives the sizes of its files, for the C program that writes as much.
        for name, case in cases.items():
            shutil.rmtree(out, ignore_errors=True)
            subprocess.run([str(binaries[0]), "run", str(case), "--out", str(out), "--no-figure"],
                           stdout=subprocess.DEVNULL, check=True)
            sizes = [str(x) for f in ("timeseries.csv", "summary.json")
                     for x in (f, (out / f).stat().st_size)]
            commands.append((f"C program writing the files of the {name} run",
                             [str(write_floor), str(out), *sizes]))
        for binary in binaries:
            m = str(binary)
            label = "magdamp" if len(binaries) == 1 else str(binary)
            commands += [
                (f"{label} --version", [m, "--version"]),
                (f"{label} run, 10 ms of the case (100 steps, 11 rows)",
                 [m, "run", str(cases["10-ms"]), "--out", str(out), "--no-figure"]),
                (f"{label} run, 10 s, rows every 10 ms (1001 rows)",
                 [m, "run", str(cases["10-ms-row"]), "--out", str(out), "--no-figure"]),
                (f"{label} run, 10 s, rows every 1 ms (10 001 rows)",
                 [m, "run", str(cases["1-ms-row"]), "--out", str(out), "--no-figure"]),
            ]
        times: list[list[float]] = [[] for _ in commands]
        for _ in range(args.repeats):
            for (name, cmd), t in zip(commands, times):
                shutil.rmtree(out, ignore_errors=True)
                before = child_cpu()
                proc = subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
                t.append((child_cpu() - before) * 1e3)
                if proc.returncode != 0:
                    sys.exit(f"`{' '.join(cmd)}` failed ({proc.returncode}): {proc.stderr.decode()}")
    print(f"uptime at the end:   {uptime()}")
    print(f"CPU time (user + system) of each process over {args.repeats} interleaved rounds:")
    width = max(len(name) for name, _ in commands)
    print(f"{'process':<{width}} {'min':>9} {'median':>9}")
    for (name, _), t in zip(commands, times):
        print(f"{name:<{width}} {min(t):>6.2f} ms {statistics.median(t):>6.2f} ms")
    return 0


if __name__ == "__main__":
    sys.exit(main())
