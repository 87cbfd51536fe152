"""Regenerate ``road_record.csv``: a deterministic, smooth but rich road record for the cross-check.

A sum of four sines (1.1, 3.7, 9.3 and 23 Hz, each zero at t = 0) plus a 4 mm half-sine bump
from 1.20 s to 1.32 s, sampled every 1 ms over 0..3 s (the scenario runs 2 s). Columns, SI:
``t_s`` (time), ``v_m_s`` (the record's slope, not used by the scenario: it checks that columns
are picked by name) and ``x_m`` (displacement).

    python3 tests/crosscheck/make_road_record.py
"""

import math
from pathlib import Path

SINES = ((1.5e-3, 1.1), (0.8e-3, 3.7), (0.3e-3, 9.3), (0.1e-3, 23.0))  # (amplitude m, frequency Hz)
BUMP_HEIGHT, BUMP_START, BUMP_LENGTH = 4.0e-3, 1.20, 0.12               # m, s, s
SAMPLE, DURATION = 1e-3, 3.0                                            # s


def displacement(t: float) -> tuple[float, float]:
    """(x, dx/dt) of the record at time t."""
    x = sum(a * math.sin(2 * math.pi * f * t) for a, f in SINES)
    v = sum(a * 2 * math.pi * f * math.cos(2 * math.pi * f * t) for a, f in SINES)
    s = (t - BUMP_START) / BUMP_LENGTH
    if 0.0 <= s <= 1.0:
        x += BUMP_HEIGHT * math.sin(math.pi * s)
        v += BUMP_HEIGHT * math.pi / BUMP_LENGTH * math.cos(math.pi * s)
    return x, v


def main() -> None:
    out = Path(__file__).with_name("road_record.csv")
    n = round(DURATION / SAMPLE)
    with open(out, "w", newline="") as fh:
        fh.write("t_s,v_m_s,x_m\n")
        for j in range(n + 1):
            t = j * SAMPLE
            x, v = displacement(t)
            fh.write(f"{t:.3f},{v:.12e},{x:.12e}\n")
    print(f"wrote {out} ({n + 1} rows)")


if __name__ == "__main__":
    main()
