#!/usr/bin/env python3
"""Cross-check magdamp's time series against an independent scipy integration of the same model.

For each scenario, runs ``magdamp run SCENARIO --out TMPDIR``, reads ``TMPDIR/timeseries.csv``,
integrates the model of MODEL.md with ``scipy.integrate.solve_ivp`` (DOP853, rtol 1e-10, per-state
atol; zero-order hold of the command between control ticks; see ``qcar_reference.py``) and
compares every column:

    nrmse = rms(magdamp - python) / rms(python)      (absolute rms error / 1e-12 when rms(python) < 1e-12)

A column passes when nrmse <= the tolerance (default 1e-4). The exit status is 1 when any column
fails (or magdamp fails on a scenario), else 0; 2 when the binary is missing. The last line
reads ``crosscheck: N passed, M failed``.

    python3 scripts/crosscheck_scipy.py                  # the two scenarios in tests/crosscheck/
    MAGDAMP_BIN=/path/to/magdamp python3 scripts/crosscheck_scipy.py --keep out/crosscheck
    python3 scripts/crosscheck_scipy.py --integrator rk4 # diagnostic: magdamp's RK4 in Python

The reference needs scenario files written in bare SI numbers (it has no unit parser).
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import qcar_reference as ref  # noqa: E402

REPO = Path(__file__).resolve().parent.parent
DEFAULT_SCENARIOS = (REPO / "tests/crosscheck/sine_pid_voltage.toml",
                     REPO / "tests/crosscheck/file_pid_voltage.toml")
ABS_FLOOR = 1e-12


@dataclass
class ColumnResult:
    """The comparison of one column of one scenario."""

    scenario: str
    column: str
    nrmse: float
    max_abs: float     # max |magdamp - python|
    t_max: float       # time of that maximum, s
    rms_ref: float     # rms(python)
    passed: bool


def nrmse(got: np.ndarray, want: np.ndarray) -> float:
    """rms(got - want) / rms(want), or the absolute rms error over 1e-12 when rms(want) < 1e-12."""
    err = float(np.sqrt(np.mean((got - want) ** 2)))
    scale = float(np.sqrt(np.mean(want ** 2)))
    return err / scale if scale >= ABS_FLOOR else err / ABS_FLOOR


def run_magdamp(binary: Path, scenario: Path, out_dir: Path) -> np.ndarray:
    """Run ``magdamp run`` and return its timeseries; RuntimeError with stderr on failure."""
    cmd = [str(binary), "run", str(scenario), "--out", str(out_dir)]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0:
        raise RuntimeError(f"`{' '.join(cmd)}` exited with {proc.returncode}:\n{proc.stderr.strip()}")
    return ref.read_timeseries(out_dir / "timeseries.csv")


def reference_run(scenario: Path, integrator: str, method: str, rtol: float) -> np.ndarray:
    """The Python reference's rows for a scenario file (module-level so that it can run in a pool)."""
    return ref.simulate(ref.load_scenario(scenario), integrator=integrator, method=method, rtol=rtol)


def compare(name: str, got: np.ndarray, want: np.ndarray, tol: float) -> list[ColumnResult]:
    """Column-by-column comparison of two timeseries with identical shape."""
    t = want[:, 0]
    results = []
    for j, col in enumerate(ref.COLUMNS):
        diff = np.abs(got[:, j] - want[:, j])
        k = int(np.argmax(diff))
        e = nrmse(got[:, j], want[:, j])
        results.append(ColumnResult(name, col, e, float(diff[k]), float(t[k]),
                                    float(np.sqrt(np.mean(want[:, j] ** 2))), bool(e <= tol)))
    return results


def print_table(results: list[ColumnResult]) -> None:
    print(f"{'scenario':<22} {'column':<18} {'nrmse':>10} {'rms(python)':>12} "
          f"{'max|diff|':>10} {'at t [s]':>9}  result")
    for r in results:
        print(f"{r.scenario:<22} {r.column:<18} {r.nrmse:>10.2e} {r.rms_ref:>12.4e} "
              f"{r.max_abs:>10.2e} {r.t_max:>9.4f}  {'ok' if r.passed else 'FAIL'}")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("scenarios", nargs="*", type=Path, default=list(DEFAULT_SCENARIOS),
                    help="scenario TOML files in bare SI numbers (default: tests/crosscheck/*_pid_voltage.toml)")
    ap.add_argument("--bin", type=Path,
                    default=Path(os.environ.get("MAGDAMP_BIN", REPO / "target/release/magdamp")),
                    help="magdamp binary (default: $MAGDAMP_BIN or <repo>/target/release/magdamp)")
    ap.add_argument("--tolerance", type=float, default=1e-4, help="largest nrmse that passes (default 1e-4)")
    ap.add_argument("--integrator", choices=("scipy", "rk4"), default="scipy",
                    help="reference integrator: solve_ivp (default) or magdamp's RK4 (diagnostic)")
    ap.add_argument("--method", default="DOP853", help="solve_ivp method (default DOP853)")
    ap.add_argument("--rtol", type=float, default=1e-10, help="solve_ivp rtol (default 1e-10)")
    ap.add_argument("--jobs", type=int, default=min(2, os.cpu_count() or 1),
                    help="reference runs in parallel (default: up to 2)")
    ap.add_argument("--keep", type=Path, help="keep magdamp's output and the reference rows under this directory")
    args = ap.parse_args(argv)

    if not args.bin.is_file():
        print(f"crosscheck: magdamp binary not found at {args.bin} "
              "(build it with `cargo build --release` or set MAGDAMP_BIN)", file=sys.stderr)
        return 2

    # the reference is the slow part (seconds per scenario): start it first, in parallel
    with ProcessPoolExecutor(max_workers=max(1, args.jobs)) as pool:
        futures = [pool.submit(reference_run, s, args.integrator, args.method, args.rtol)
                   for s in args.scenarios]
        results: list[ColumnResult] = []
        failures: list[str] = []
        for scenario, fut in zip(args.scenarios, futures):
            name = scenario.stem
            if args.keep:
                out_dir = args.keep / name
                if out_dir.exists():
                    shutil.rmtree(out_dir)
                out_dir.mkdir(parents=True)
                tmp = None
            else:
                tmp = tempfile.TemporaryDirectory(prefix=f"crosscheck-{name}-")
                out_dir = Path(tmp.name)
            try:
                got = run_magdamp(args.bin, scenario, out_dir)
                want = fut.result()
            except (RuntimeError, ValueError, ref.ScenarioError) as exc:
                failures.append(f"{name}: {exc}")
                results += [ColumnResult(name, c, float("nan"), float("nan"), float("nan"), float("nan"), False)
                            for c in ref.COLUMNS]
                continue
            finally:
                if args.keep is None and tmp is not None:
                    tmp.cleanup()
            if args.keep:
                header = ",".join(ref.COLUMNS)
                np.savetxt(out_dir / "reference.csv", want, delimiter=",", header=header, comments="",
                           fmt="%.17g")
            if got.shape != want.shape:
                failures.append(f"{name}: magdamp wrote {got.shape[0]} rows x {got.shape[1]} columns, "
                                f"the reference has {want.shape[0]} x {want.shape[1]}")
                results += [ColumnResult(name, c, float("nan"), float("nan"), float("nan"), float("nan"), False)
                            for c in ref.COLUMNS]
                continue
            results += compare(name, got, want, args.tolerance)

    print(f"reference: {args.integrator}"
          + (f" ({args.method}, rtol {args.rtol:g})" if args.integrator == "scipy" else " (h from the scenario)")
          + f"; tolerance nrmse <= {args.tolerance:g}; magdamp: {args.bin}")
    print_table(results)
    for f in failures:
        print(f"error: {f}", file=sys.stderr)
    n_pass = sum(r.passed for r in results)
    n_fail = len(results) - n_pass
    print(f"crosscheck: {n_pass} passed, {n_fail} failed")
    return 1 if n_fail else 0


if __name__ == "__main__":
    sys.exit(main())
