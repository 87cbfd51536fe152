#!/usr/bin/env python3
"""The scenario's own loop of ``magdamp linear`` against an independent build in python-control.

For each scenario, ``magdamp linear`` writes ``own_loop.json`` with the continuous plant (A, B, C, D;
inputs road and command), the control period and the controller's parameters, and
``loop_step.csv`` with its step response. This script rebuilds the sampled loop on its own:

* the plant discretised with ``control.c2d(..., method="zoh")`` (python-control / scipy, not
  magdamp's exponential);
* the controller written as transfer functions in ``z`` from the laws as the documentation states
  them (PID ``K_p + K_i T z/(z−1) + K_d/(T_f+T) (z−1)/(z−a)``, velocity estimate
  ``(z−1)/((T_v+T)(z−κ))``, latency ``z^−n``), joined to the plant with ``control.interconnect``;

and checks magdamp's numbers against it:

* the discretised plant (entries, 1e-9 relative to the largest);
* the closed-loop poles (sorted, 1e-6 relative; poles at z = 0, pure delays of a realisation, left
  out on both sides);
* every phase and gain crossover of the loop transfer, found here on python-control's own
  evaluation of ``L(z)`` on the unit circle (a dense grid refined by ``scipy.optimize.brentq``),
  and the margins reported under ``control.stability_margins``' rules (1e-6 relative);
* the step response to a 1 m road step at the ticks (1e-6 of the largest value);
* the closed-loop stationary RMS on the ISO 8608 road: the road's shaping filter added as a state,
  its noise over a period by Van Loan's exponential (``scipy.linalg.expm``), the covariance from
  ``scipy.linalg.solve_discrete_lyapunov`` (1e-6 relative).

Exit status 0 when every check passes.
"""

from __future__ import annotations

import argparse
import csv
import json
import subprocess
import sys
import tempfile
from pathlib import Path

import control
import numpy as np
import scipy.linalg
import scipy.optimize

REPO = Path(__file__).resolve().parent.parent
CASES = {
    "PID with integral, ideal actuator, 2 ms tick": "tests/control/pid_force_iso.toml",
    "PID, 3000-turn coil, one tick of latency": "tests/control/pid_coil_iso.toml",
    "skyhook, ideal 2 kN actuator": "tests/control/skyhook_iso_c.toml",
    "LQR, ideal 200 N actuator": "tests/control/lqr_force.toml",
}
OUT_NAMES = ["bd", "acc", "defl", "rate", "tyre"]
N0 = 0.1


def z_tf(num, den, dt):
    return control.tf(num, den, dt)


def law_blocks(own: dict, g: float, dt: float) -> list:
    """SISO blocks from the readings ms, mu, mr to partial commands u1.. (summed into u)."""
    p = own["parameters"]
    t = dt
    blocks = []
    kind = own["kind"]
    if kind == "pid":
        kp, ki, kd, tf_ = p["kp"], p["ki"], p["kd"], p["derivative_filter_s"]
        a = tf_ / (tf_ + t)
        b = kd / (tf_ + t)
        c = z_tf([kp], [1], dt) + z_tf([b, -b], [1, -a], dt)
        if ki != 0.0:
            c = c + z_tf([ki * t, 0], [1, -1], dt)
        blocks.append((-c, "ms"))
        if p["measure"] == "deflection":
            blocks.append((c, "mu"))
        return blocks
    tv = p["velocity_filter_s"]
    kappa = tv / (tv + t)
    v = z_tf([1, -1], [tv + t, -(tv + t) * kappa], dt)
    per_newton = 1.0 / g
    if kind in ("skyhook", "groundhook", "hybrid"):
        # F = −c_sky v̂_s + c_gnd (v̂_s − δ̂̇) = −c_sky V x_s + c_gnd V x_u
        cs, cg = p["sky_damping"], p["ground_damping"]
        if cs:
            blocks.append((-cs * per_newton * v, "ms"))
        if cg:
            blocks.append((cg * per_newton * v, "mu"))
        return blocks
    if kind == "lqr":
        k0, k1, k2, k3 = p["lqr_gain"]
        # F = −(K0 + K2 V) x_s − (K1 + K3 V) x_u + (K0 + K1) x_t
        blocks.append((-(k0 + k2 * v) * per_newton, "ms"))
        blocks.append((-(k1 + k3 * v) * per_newton, "mu"))
        blocks.append((z_tf([(k0 + k1) * per_newton], [1], dt), "mr"))
        return blocks
    raise ValueError(f"no independent law for {kind}")


def plant_system(a, b, c, d, dt, road_state=None):
    """The discrete plant with outputs OUT_NAMES + xs, xu (+ road reading)."""
    n = a.shape[0]
    sel = np.zeros((2, n))
    sel[0, 0] = 1.0
    sel[1, 1] = 1.0
    cc = np.vstack([c, sel])
    dd = np.vstack([d, np.zeros((2, d.shape[1]))])
    sysc = control.ss(a, b, cc, dd)
    return control.c2d(sysc, dt, method="zoh")


def delay(name_in, name_out, n, dt):
    if n == 0:
        return control.tf([1], [1], dt, inputs=name_in, outputs=name_out)
    den = [1] + [0] * n
    return control.tf([1], den, dt, inputs=name_in, outputs=name_out)


def build(own: dict, g: float, plant_d, inputs: list[str], road_reading: str | None):
    """The closed loop as an interconnection, input the road (held per tick)."""
    dt = own["period_s"]
    lat = own["parameters"]["latency_ticks"]
    plant = control.ss(plant_d, inputs=inputs, outputs=OUT_NAMES + ["xs", "xu"], name="plant")
    parts = [plant, delay("xs", "ms", lat, dt), delay("xu", "mu", lat, dt)]
    if road_reading is not None:
        parts.append(delay(road_reading, "mr", lat, dt))
    blocks = law_blocks(own, g, dt)
    names = []
    for k, (tf_, src) in enumerate(blocks):
        if src == "mr" and road_reading is None:
            continue
        name = f"u{k}"
        names.append(name)
        parts.append(control.tf(tf_, inputs=src, outputs=name))
    ext = [i for i in inputs if i != "u"]
    # Closed: the sum of the law's parts drives the plant's command.
    sys_parts = [control.ss(p) for p in parts]
    sys_parts.append(control.ss([], [], [], [[1.0] * len(names)], dt, inputs=names, outputs="u"))
    return control.interconnect(sys_parts, inplist=ext, outlist=OUT_NAMES + ["u"],
                                check_unused=False)


def loop_transfer(own: dict, g: float, plant_d) -> control.StateSpace:
    dt = own["period_s"]
    lat = own["parameters"]["latency_ticks"]
    plant = control.ss(plant_d, inputs=["r", "u"], outputs=OUT_NAMES + ["xs", "xu"])
    parts = [plant, control.ss(delay("xs", "ms", lat, dt)), control.ss(delay("xu", "mu", lat, dt))]
    names = []
    for k, (tf_, src) in enumerate(law_blocks(own, g, dt)):
        if src == "mr":
            continue  # the road is zero in the loop transfer
        names.append(f"u{k}")
        parts.append(control.ss(control.tf(tf_, inputs=src, outputs=f"u{k}")))
    # L = −(the law's command): negative feedback, 1 + L = 0 at the closed-loop poles.
    parts.append(control.ss([], [], [], [[-1.0] * len(names)], dt, inputs=names, outputs="l"))
    return control.interconnect(parts, inplist=["u"], outlist=["l"], check_unused=False)


def sorted_poles(z):
    z = np.asarray([p for p in z if abs(p) > 1e-7])
    return z[np.lexsort((np.round(z.imag, 9), np.round(z.real, 9)))]


def compare_poles(got, want, what, failures):
    got, want = sorted_poles(got), sorted_poles(want)
    if len(got) != len(want):
        failures.append(f"{what}: {len(got)} poles in magdamp, {len(want)} independent")
        return
    # Greedy nearest matching.
    left = list(want)
    worst = 0.0
    for p in got:
        j = int(np.argmin([abs(p - q) for q in left]))
        worst = max(worst, abs(p - left[j]) / max(abs(left[j]), 1e-3))
        left.pop(j)
    if worst > 1e-6:
        failures.append(f"{what}: closed-loop poles differ by {worst:.2e} (relative)")


def crossovers(l, dt: float, lo: float, nyq: float) -> dict:
    """Phase and gain crossovers of L from python-control's evaluation of L(z) on the unit circle:
    a 20 000-point log grid from lo to Nyquist, each sign change refined by scipy's brentq; L is
    real at z = 1 and z = −1, which count when L is negative there. Margins as python-control's
    stability_margins defines them (GM = 1/|L|, PM = mod(arg L, 360°) − 180°; reported: the GM
    nearest 1 in ratio, the PM smallest in magnitude)."""
    def h(f):
        return complex(np.squeeze(l(np.exp(2j * np.pi * f * dt))))
    f = np.geomspace(lo, nyq, 20000)
    f[-1] = nyq
    v = np.array([h(x) for x in f])
    pcs, gcs = [], []
    for f_end, z in ((0.0, 1.0), (nyq, -1.0)):
        val = complex(np.squeeze(l(z)))
        # A pole there (an integrator at z = 1) is no crossover.
        if np.isfinite(val) and abs(val) < 1e9 and val.real < 0 and abs(val.imag) <= 1e-9 * abs(val):
            pcs.append((f_end, 1 / abs(val)))
    for k in range(len(f) - 1):
        if (v[k].imag < 0) != (v[k + 1].imag < 0) and k + 1 < len(f) - 1:
            x = scipy.optimize.brentq(lambda q: h(q).imag, f[k], f[k + 1], xtol=1e-14, rtol=1e-13)
            if h(x).real < 0:
                pcs.append((x, 1 / abs(h(x))))
        if (abs(v[k]) < 1) != (abs(v[k + 1]) < 1):
            x = scipy.optimize.brentq(lambda q: abs(h(q)) - 1, f[k], f[k + 1], xtol=1e-14,
                                      rtol=1e-13)
            gcs.append((x, np.remainder(np.angle(h(x), deg=True), 360.0) - 180.0))
    pcs.sort()
    finite = [c for c in pcs if np.isfinite(c[1])]
    gm = min(finite, key=lambda c: abs(np.log(c[1])))[1] if finite else float("inf")
    pm = min(gcs, key=lambda c: abs(c[1]))[1] if gcs else float("inf")
    return {"phase_crossovers": pcs, "gain_crossovers": gcs, "gain_margin": gm,
            "phase_margin": pm}


def van_loan(a, q, t):
    n = a.shape[0]
    big = np.zeros((2 * n, 2 * n))
    big[:n, :n] = -a * t
    big[:n, n:] = q * t
    big[n:, n:] = a.T * t
    e = scipy.linalg.expm(big)
    phi = e[n:, n:].T
    return phi, phi @ e[:n, n:]


def check(name: str, scenario: str, binary: Path) -> list[str]:
    failures: list[str] = []
    with tempfile.TemporaryDirectory(prefix="loop-check-") as tmp:
        subprocess.run([str(binary), "linear", str(REPO / scenario), "--points", "60",
                        "--out", tmp], check=True, stdout=subprocess.DEVNULL)
        own = json.loads((Path(tmp) / "own_loop.json").read_text())
        lin = json.loads((Path(tmp) / "linear.json").read_text())
        with open(Path(tmp) / "loop_step.csv") as f:
            step_rows = [r for r in csv.DictReader(f) if r["response"] == "road_step"]
    if own["status"] != "linear":
        return [f"{name}: magdamp did not analyse the loop: {own}"]
    dt = own["period_s"]
    a = np.array(own["plant"]["a"])
    b = np.array(own["plant"]["b"])
    c = np.array(own["plant"]["c"])
    d = np.array(own["plant"]["d"])
    # The coil's force per command from the plant's force column against the model's (1/m_s).
    bf = np.array(lin["model"]["b"])[2, 1]
    g = b[2, 1] / bf if a.shape[0] == 4 else None
    if g is None:
        return [f"{name}: the independent build handles plants without a coil state only"]

    plant_d = plant_system(a, b, c, d, dt)
    ad = np.array(own["plant_discrete"]["a"])
    bd = np.array(own["plant_discrete"]["b"])
    for label, got, want in (("Phi", ad, plant_d.A[:4, :4]), ("Gamma", bd, plant_d.B)):
        err = np.max(np.abs(got - want)) / np.max(np.abs(want))
        if err > 1e-9:
            failures.append(f"{name}: discretised plant {label} differs by {err:.2e}")

    closed = build(own, g, plant_d, ["r", "u"], "r")
    mag_closed = np.array(own["closed_loop"]["a"])
    compare_poles(np.linalg.eigvals(mag_closed), closed.poles(), name, failures)

    l = loop_transfer(own, g, plant_d)
    m = own["margins"]
    lo, nyq = m["searched_hz"]
    ref = crossovers(l, dt, lo, nyq)
    for label, key, unit in (("phase crossover", "phase_crossovers", "gain margin"),
                             ("gain crossover", "gain_crossovers", "phase margin")):
        got = [(c["frequency_hz"], c["margin"]) for c in m[key]]
        want = ref[key]
        if len(got) != len(want):
            failures.append(f"{name}: {len(got)} {label}s in magdamp {got}, {len(want)} "
                            f"independent {want}")
            continue
        for (fg, mg), (fw, mw) in zip(got, want):
            # A gain margin above 1e6 sits at a near-zero of L, where |L| is rounding: both large.
            same_margin = abs(mg - mw) <= 1e-6 * max(abs(mw), 1) or min(mg, mw) > 1e6
            if not (abs(fg - fw) <= 1e-6 * max(fw, 1e-3) and same_margin):
                failures.append(f"{name}: {label} magdamp {fg} Hz ({unit} {mg}), independent "
                                f"{fw} Hz ({mw})")
    got_gm = m["gain_margin"]["margin"] if m["gain_margin"] else float("inf")
    got_pm = m["phase_margin"]["margin"] if m["phase_margin"] else float("inf")
    gm, pm = ref["gain_margin"], ref["phase_margin"]
    for label, got, want in (("gain margin", got_gm, gm), ("phase margin", got_pm, pm)):
        if not (got == want or abs(got - want) <= 1e-6 * abs(want)):
            failures.append(f"{name}: reported {label} magdamp {got}, independent {want}")
    # Step response to a 1 m road step, at the ticks.
    steps = len(step_rows)
    times = np.array([float(r["time_s"]) for r in step_rows])
    k = np.rint(times / dt).astype(int)
    n_ticks = k[-1] + 1
    resp = control.forced_response(closed, T=np.arange(n_ticks) * dt, U=np.ones((1, n_ticks)))
    y = np.asarray(resp.outputs)
    for idx, col in ((0, "loop_body_disp_m"), (1, "loop_body_acc_m_s2"), (2, "loop_deflection_m"),
                     (4, "loop_tire_load_N")):
        got = np.array([float(r[col]) for r in step_rows])
        want = y[idx, k]
        err = np.max(np.abs(got - want)) / max(np.max(np.abs(want)), 1e-300)
        if err > 1e-6:
            failures.append(f"{name}: step response {col} differs by {err:.2e} of its largest value")

    rms = own.get("stationary_rms")
    if rms is not None:
        decay = 2 * np.pi * rms["lower_cutoff_1_m"] * rms["speed_m_s"]
        sigma = np.pi * N0 * np.sqrt(2 * rms["roughness_m3"] * rms["speed_m_s"])
        n = a.shape[0]
        aa = np.zeros((n + 1, n + 1))
        aa[:n, :n] = a
        aa[:n, n] = b[:, 0]
        aa[n, n] = -decay
        q = np.zeros((n + 1, n + 1))
        q[n, n] = sigma**2
        _, qd = van_loan(aa, q, dt)
        # The noise as an input w with B_w B_wᵀ = Q_d.
        w_eig, w_vec = np.linalg.eigh(qd)
        bw = w_vec @ np.diag(np.sqrt(np.clip(w_eig, 0, None)))
        cc = np.hstack([c, d[:, :1]])
        sel = np.zeros((3, n + 1))
        sel[0, 0] = sel[1, 1] = sel[2, n] = 1.0
        phi = scipy.linalg.expm(aa * dt)
        big = np.zeros((n + 2, n + 2))
        big[: n + 1, : n + 1] = aa * dt
        big[: n + 1, n + 1] = np.append(b[:, 1], 0.0) * dt
        e = scipy.linalg.expm(big)
        gam = e[: n + 1, n + 1 :]
        ws = [f"w{i}" for i in range(n + 1)]
        # The road reading is the road state: give it as an output of the plant block.
        pd_ = control.ss(phi, np.hstack([bw, gam]), np.vstack([cc, sel]),
                         np.hstack([np.zeros((cc.shape[0] + 3, n + 1)),
                                    np.vstack([d[:, 1:2], [[0.0], [0.0], [0.0]]])]), dt,
                         inputs=ws + ["u"], outputs=OUT_NAMES + ["xs", "xu", "xr"])
        lat = own["parameters"]["latency_ticks"]
        parts = [pd_, control.ss(delay("xs", "ms", lat, dt)), control.ss(delay("xu", "mu", lat, dt)),
                 control.ss(delay("xr", "mr", lat, dt))]
        names = []
        for kk, (tf_, src) in enumerate(law_blocks(own, g, dt)):
            names.append(f"u{kk}")
            parts.append(control.ss(control.tf(tf_, inputs=src, outputs=f"u{kk}")))
        parts.append(control.ss([], [], [], [[1.0] * len(names)], dt, inputs=names, outputs="u"))
        cl = control.interconnect(parts, inplist=ws, outlist=OUT_NAMES + ["u"], check_unused=False)
        p = scipy.linalg.solve_discrete_lyapunov(cl.A, cl.B @ cl.B.T)
        cov = cl.C @ p @ cl.C.T + cl.D @ cl.D.T
        want = np.sqrt(np.diag(cov))
        got = rms["closed"]
        for idx, key in ((0, "body_disp_m"), (1, "body_acc_m_s2"), (2, "deflection_m"),
                         (4, "tire_force_n"), (5, "command")):
            if not abs(got[key] - want[idx]) <= 1e-6 * want[idx]:
                failures.append(f"{name}: stationary RMS {key} magdamp {got[key]:.9e}, "
                                f"independent {want[idx]:.9e}")
    print(f"{name}: gain margin {got_gm:.4g} (independent {gm:.4g}), phase margin "
          f"{got_pm:.4g} deg (independent {pm:.4g}), {len(sorted_poles(closed.poles()))} poles, "
          f"{steps} step samples" + (f", RMS body acc {rms['closed']['body_acc_m_s2']:.5g} m/s^2"
                                     if rms else ""))
    return failures


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--bin", type=Path, default=REPO / "target/release/magdamp")
    args = ap.parse_args()
    failures = []
    for name, scenario in CASES.items():
        failures += check(name, scenario, args.bin)
    for f in failures:
        print("FAIL", f)
    print("all checks passed" if not failures else f"{len(failures)} checks failed")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
