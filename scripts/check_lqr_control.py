#!/usr/bin/env python3
"""magdamp's LQR design against python-control's ``lqr`` on the same matrices.

For each scenario, ``magdamp linear`` writes ``linear.json`` with the linear model (A, B, C, D), the
LQR weights (Q, R, N), magdamp's gain K and its closed-loop eigenvalues. This script takes A, the
force column of B, Q, R and N from that file, solves the Riccati equation with
``control.lqr(A, B, Q, R, N)`` (independent of magdamp's solver), and checks

* the gain: ``|K_magdamp − K_control| ≤ 1e-6 |K_control|`` (norms), and per entry relative to the
  largest entry;
* the closed-loop eigenvalues: those of ``A − B K_control`` against magdamp's, sorted, within
  1e-6 relative to their magnitude;
* that magdamp's weights are the ones its README states: ``Q = C_zᵀ W C_z`` etc. rebuilt here from
  C, D and the scales in the file.

Exit status 0 when every check passes.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path

import control
import numpy as np

REPO = Path(__file__).resolve().parent.parent
CASES = {
    "paper (default weights, the paper's 100-turn coil)": "paper",
    "ideal 200 N actuator": str(REPO / "tests/control/lqr_force.toml"),
    "3000-turn coil": str(REPO / "tests/control/strong_coil.toml"),
}
RTOL = 1e-6


def weights_from_scales(lin: dict) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Q, R, N of the README's cost, rebuilt from C, D and the Bryson scales."""
    c = np.array(lin["model"]["c"])
    d = np.array(lin["model"]["d"])
    lq = lin["lqr"]
    scales = [lq["acceleration_scale_m_s2"], lq["deflection_scale_m"], None, lq["tire_load_scale_n"]]
    q = np.zeros((4, 4))
    n = np.zeros((4, 1))
    r = 1.0 / lq["force_scale_n"] ** 2
    for row, s in enumerate(scales):
        if s is None:
            continue
        w = 1.0 / s**2
        cz = c[row : row + 1, :]
        dz = d[row, 1]
        q += w * cz.T @ cz
        n += w * cz.T * dz
        r += w * dz * dz
    return q, np.array([[r]]), n


def check(name: str, scenario: str, binary: Path) -> list[str]:
    failures = []
    with tempfile.TemporaryDirectory(prefix="lqr-check-") as tmp:
        subprocess.run([str(binary), "linear", scenario, "--points", "20", "--out", tmp],
                       check=True, stdout=subprocess.DEVNULL)
        lin = json.loads((Path(tmp) / "linear.json").read_text())
    a = np.array(lin["model"]["a"])
    b = np.array(lin["model"]["b"])[:, 1:2]
    lq = lin["lqr"]
    q, r, n = (np.array(lq[k]) for k in ("q", "r", "n"))

    q2, r2, n2 = weights_from_scales(lin)
    for label, got, want in (("Q", q, q2), ("R", r, r2), ("N", n, n2)):
        err = np.linalg.norm(got - want) / max(np.linalg.norm(want), 1e-300)
        if err > 1e-12:
            failures.append(f"{name}: {label} differs from the README's formula by {err:.2e}")

    k_ref, _, _ = control.lqr(a, b, q, r, n)
    k_ref = np.asarray(k_ref).reshape(-1)
    k = np.array(lq["gain"])
    k_err = np.linalg.norm(k - k_ref) / np.linalg.norm(k_ref)
    k_entry = np.max(np.abs(k - k_ref)) / np.max(np.abs(k_ref))

    eig_ref = np.linalg.eigvals(a - b @ k_ref.reshape(1, -1))
    eig = np.array([complex(m["re"], m["im"]) for m in lq["closed_loop_modes"]])
    key = lambda z: (round(abs(z), 9), z.imag)  # noqa: E731
    eig_ref = np.array(sorted(eig_ref, key=key))
    eig = np.array(sorted(eig, key=key))
    e_err = np.max(np.abs(eig - eig_ref) / np.abs(eig_ref))

    ok = k_err <= RTOL and k_entry <= RTOL and e_err <= RTOL
    print(f"{'ok  ' if ok else 'FAIL'} {name}")
    print(f"     K magdamp  {np.array2string(k, precision=10)}")
    print(f"     K control  {np.array2string(k_ref, precision=10)}")
    print(f"     gain error {k_err:.2e} (norm), {k_entry:.2e} (worst entry / largest); "
          f"closed-loop eigenvalue error {e_err:.2e}; bound {RTOL:g}")
    if not ok:
        failures.append(f"{name}: gain error {k_err:.2e}/{k_entry:.2e}, eigenvalue error {e_err:.2e}")
    return failures


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--bin", type=Path, default=REPO / "target/release/magdamp")
    args = ap.parse_args(argv)
    print(f"python-control {control.__version__}")
    failures = []
    for name, scenario in CASES.items():
        failures += check(name, scenario, args.bin)
    passed = len(CASES) - len({f.split(':')[0] for f in failures})
    for f in failures:
        print("FAIL:", f)
    print(f"lqr check: {passed} passed, {len(CASES) - passed} failed")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
