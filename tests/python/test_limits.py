"""The `magdamp` Python package against hostile input: a scenario dict that contains itself or
nests 20 000 deep, a recorded run too large for memory, Ctrl-C during a long run. Each one runs in
a child interpreter, so that a crash (SIGSEGV, SIGABRT) fails its test instead of the whole
session.
"""

from __future__ import annotations

import signal
import subprocess
import sys
import textwrap
import time


def child(code: str, timeout: float = 120) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", textwrap.dedent(code)], capture_output=True,
                          text=True, timeout=timeout)


def test_a_dict_that_contains_itself_is_a_scenario_error_not_a_crash():
    proc = child("""
        import magdamp
        d = {"preset": "paper"}
        d["road"] = d
        try:
            magdamp.run(d)
        except magdamp.ScenarioError as e:
            print("refused:", e)
        l = []
        l.append(l)
        try:
            magdamp.run({"preset": "paper", "road": {"kind": "file", "x": l}})
        except magdamp.ScenarioError as e:
            print("refused:", e)
    """)
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.splitlines()
    assert len(lines) == 2, proc.stdout
    assert lines[0] == "refused: road: a dict or list that contains itself", lines[0]
    assert "road.x" in lines[1] and "contains itself" in lines[1], lines[1]


def test_a_dict_nested_20000_deep_is_a_scenario_error_not_a_crash():
    proc = child("""
        import magdamp
        d = {}
        inner = d
        for _ in range(20000):
            inner["a"] = {}
            inner = inner["a"]
        try:
            magdamp.run({"preset": "paper", "road": d})
        except magdamp.ScenarioError as e:
            print("refused:", e)
    """)
    assert proc.returncode == 0, proc.stderr
    assert "nested deeper than 32 levels" in proc.stdout, proc.stdout
    assert proc.stdout.startswith("refused: road.a.a."), proc.stdout


def test_a_recorded_run_larger_than_memory_is_a_memory_error_before_it_starts():
    # 1e5 s at the default 1 ms output step: 1e8 rows, about 50 GB with the numpy columns.
    proc = child("""
        import magdamp, time
        start = time.monotonic()
        try:
            magdamp.run({"preset": "paper", "simulation": {"duration": "1e5 s"},
                         "road": {"kind": "sine", "amplitude": "1 mm", "frequency": "2 Hz"}})
        except MemoryError as e:
            print("refused in", round(time.monotonic() - start), "s:", e)
    """)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.startswith("refused in 0 s:"), proc.stdout
    assert "record=False" in proc.stdout, proc.stdout


def test_ctrl_c_stops_a_long_run_with_keyboard_interrupt():
    # A 1e5 s run without recording takes minutes; SIGINT after a second must end it within a
    # block of steps.
    code = textwrap.dedent("""
        import magdamp, sys, time
        print("started", flush=True)
        start = time.monotonic()
        try:
            magdamp.run({"preset": "paper", "simulation": {"duration": "1e5 s"},
                         "road": {"kind": "sine", "amplitude": "1 mm", "frequency": "2 Hz"}},
                        record=False)
            print("finished")
        except KeyboardInterrupt:
            print("interrupted after", round(time.monotonic() - start, 1), "s")
    """)
    proc = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    assert proc.stdout.readline().strip() == "started"
    time.sleep(1.0)
    proc.send_signal(signal.SIGINT)
    try:
        out, err = proc.communicate(timeout=30)
    finally:
        proc.kill()
    assert proc.returncode == 0, err
    assert out.startswith("interrupted after"), out + err
