//! The practical limit of one metrics-only run of the `paper` preset, against the engine.
//!
//! `limit_loop` is the same model written as one monolithic loop: no traits, no boxed controller,
//! no sensor stage (the preset's sensors are ideal), no observer, no windows — the quarter car,
//! hybrid magnet in current mode, RK4 at 0.1 ms with the road interpolated at the stage times, the
//! PID every 1 ms, the band-limited white-noise road drawn from the same seeded stream, and the
//! whole-run metrics the sweep reports (RMS, peak, trough of body displacement, body acceleration,
//! deflection and tyre force, mean power and coil loss, ISO 2631 Wk RMS and VDV) at each 1 ms row.
//! It is a benchmark reference only; the one model the tools run is `magdamp_core::Plant::step`.
//!
//! Before timing, the loop's metrics are checked against the engine's (relative 1e-9), so the
//! limit does the same work. `engine_metrics_only` is `magdamp_core::simulate(&paper, &mut ())`,
//! exactly what a sweep worker runs. `scripts/bench_batch.py` prints their ratio.

use criterion::{criterion_group, criterion_main, Criterion};
use magdamp_core::analysis::iso2631::ComfortAccumulator;
use magdamp_core::control::ControllerSpec;
use magdamp_core::magnet::MU0;
use magdamp_core::road::RoadSpec;
use magdamp_core::{simulate, Scenario};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use std::hint::black_box;

/// What the limit loop computes: the whole-run numbers of a sweep row.
#[derive(Debug)]
struct Metrics {
    rms: [f64; 4],
    peak: [f64; 4],
    trough: [f64; 4],
    power: f64,
    loss: f64,
    wk_rms: f64,
    vdv: f64,
}

#[inline(never)]
fn limit_loop(s: &Scenario) -> Metrics {
    let qc = &s.quarter_car;
    let (ms, mu) = (qc.vehicle.sprung_mass, qc.vehicle.unsprung_mass);
    let (inv_ms, inv_mu) = (1.0 / ms, 1.0 / mu);
    let ks = qc.spring_stiffness;
    let kt = qc.vehicle.tire_stiffness;
    let w_limit = (ms + mu) * 9.80665;
    let (c, cq) = (qc.damper.linear, qc.damper.quadratic);
    let m = &qc.magnet;
    let z0 = m.static_gap;
    let z_stop = m.stop_gap;
    let k_stop = m.stop_stiffness.unwrap_or(100.0 * ks);
    let offset = m.thickness * m.core_area / (m.relative_permeability * m.pole_area);
    let pm = m.coercivity * m.thickness;
    let half_mu0_s = 0.5 * MU0 * m.core_area;
    let turns = m.turns;
    let force = |z: f64, i: f64| {
        let xe = z.max(z_stop) + offset;
        let mmf = turns * i + pm;
        half_mu0_s * mmf * mmf / (xe * xe)
    };
    let f_static = force(z0, 0.0);
    let r = qc.coil.resistance;
    let i_limit = qc.driver.max_current.min(qc.driver.max_voltage / r);

    let ControllerSpec::Pid(pid) = &s.controller else {
        panic!("the paper preset runs a PID");
    };
    let RoadSpec::WhiteNoise(noise) = &s.road else {
        panic!("the paper preset's road is band-limited white noise");
    };
    let h = s.simulation.step;
    let steps = (s.simulation.duration / h).round() as usize;
    let per_control = (s.control_period / h).round() as usize;
    let per_output = (s.simulation.output_step / h).round() as usize;
    let tc = s.control_period;
    let (kp, kd, tf) = (pid.kp, pid.kd, pid.derivative_filter);
    let d_keep = tf / (tf + tc);
    let d_gain = kd / (tf + tc);

    // The road stream of the white-noise generator: a new held value at each multiple of T_s.
    let mut rng = ChaCha8Rng::seed_from_u64(s.simulation.seed);
    let scale = noise.gain * (noise.power / noise.sample_time).sqrt();
    let clip = noise.limit.unwrap_or(f64::INFINITY);
    let steps_per_hold = noise.sample_time / h;
    let (mut next_hold, mut holds, mut held) = (0u64, 0u64, 0.0f64);
    let mut road_k = 0u64;
    let mut next_road = || {
        if road_k >= next_hold {
            holds += 1;
            next_hold = (holds as f64 * steps_per_hold * (1.0 - 1e-12)).ceil() as u64;
            let xi: f64 = rng.sample(StandardNormal);
            held = (scale * xi).clamp(-clip, clip);
        }
        road_k += 1;
        held
    };

    // State [x_s, x_u, v_s, v_u]; accelerations of the current-mode quarter car.
    let acc = |y: &[f64; 4], road: f64, i: f64| -> (f64, f64, f64) {
        let defl = y[0] - y[1];
        let v = y[2] - y[3];
        let gap = z0 + defl;
        let f_act = -(force(gap, i) - f_static);
        let stop = if gap < z_stop {
            k_stop * (z_stop - gap)
        } else {
            0.0
        };
        let fd = c * v + cq * v * v.abs();
        let tire = (kt * (road - y[1])).max(-w_limit);
        let susp = -ks * defl - fd + f_act + stop;
        (susp * inv_ms, (tire - susp) * inv_mu, tire)
    };

    let mut y = [0.0f64; 4];
    let mut road = next_road();
    let (mut current, mut derivative, mut previous) = (0.0f64, 0.0f64, None::<f64>);
    let mut sum_sq = [0.0f64; 4];
    let mut peak = [f64::NEG_INFINITY; 4];
    let mut trough = [f64::INFINITY; 4];
    let (mut power, mut loss, mut rows) = (0.0f64, 0.0f64, 0u64);
    let mut comfort = ComfortAccumulator::new(s.simulation.output_step).expect("1 kHz rows");

    for k in 0..=steps {
        if k < steps && k % per_control == 0 {
            let x = y[0];
            let e = pid.setpoint - x;
            let d = match previous {
                None => 0.0,
                Some(p) => d_keep * derivative - d_gain * (x - p),
            };
            derivative = d;
            previous = Some(x);
            current = (kp * e + d).clamp(-i_limit, i_limit);
        }
        if k % per_output == 0 {
            let (a_s, _, tire) = acc(&y, road, current);
            let values = [y[0], a_s, y[0] - y[1], tire];
            for j in 0..4 {
                sum_sq[j] += values[j] * values[j];
                peak[j] = peak[j].max(values[j]);
                trough[j] = trough[j].min(values[j]);
            }
            power += r * current * current;
            loss += current * current * r;
            comfort.add(a_s);
            rows += 1;
        }
        if k == steps {
            break;
        }
        let road_next = next_road();
        let delta = road_next - road;
        let rates = |tau: f64, y: &[f64; 4]| {
            let (a_s, a_u, _) = acc(y, road + tau * delta, current);
            [y[2], y[3], a_s, a_u]
        };
        let step = |y: &[f64; 4], a: f64, k: &[f64; 4]| {
            [
                y[0] + a * k[0],
                y[1] + a * k[1],
                y[2] + a * k[2],
                y[3] + a * k[3],
            ]
        };
        let k1 = rates(0.0, &y);
        let k2 = rates(0.5, &step(&y, 0.5 * h, &k1));
        let k3 = rates(0.5, &step(&y, 0.5 * h, &k2));
        let k4 = rates(1.0, &step(&y, h, &k3));
        let sixth = h / 6.0;
        for j in 0..4 {
            y[j] += sixth * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]);
        }
        road = road_next;
    }
    let n = rows as f64;
    let c = comfort.comfort();
    Metrics {
        rms: sum_sq.map(|s| (s / n).sqrt()),
        peak,
        trough,
        power: power / n,
        loss: loss / n,
        wk_rms: c.wk_rms_m_s2,
        vdv: c.vdv_m_s1_75,
    }
}

fn check_same_work(scenario: &Scenario) {
    let engine = simulate(scenario, &mut ()).expect("the preset runs");
    let limit = limit_loop(scenario);
    let w = &engine.whole;
    let stats = [
        w.body_disp_m,
        w.body_acc_m_s2,
        w.deflection_m,
        w.tire_force_n,
    ];
    let comfort = engine.comfort.expect("1 kHz rows have comfort metrics");
    let mut pairs = vec![
        (limit.power, engine.power_w.mean_electrical),
        (limit.loss, engine.power_w.mean_coil_loss),
        (limit.wk_rms, comfort.wk_rms_m_s2),
        (limit.vdv, comfort.vdv_m_s1_75),
    ];
    for (j, s) in stats.iter().enumerate() {
        pairs.extend([
            (limit.rms[j], s.rms),
            (limit.peak[j], s.peak),
            (limit.trough[j], s.trough),
        ]);
    }
    for (i, (a, b)) in pairs.iter().enumerate() {
        let rel = (a - b).abs() / b.abs().max(1e-300);
        assert!(
            rel < 1e-9,
            "limit loop and engine disagree on metric {i}: {a:e} against {b:e} (relative {rel:e})"
        );
    }
}

fn paper(c: &mut Criterion) {
    let scenario = magdamp_scenario::load("paper").expect("the embedded preset parses");
    check_same_work(&scenario);
    let mut group = c.benchmark_group("paper_10s");
    group.bench_function("limit_loop", |b| {
        b.iter(|| limit_loop(black_box(&scenario)))
    });
    group.bench_function("engine_metrics_only", |b| {
        b.iter(|| simulate(black_box(&scenario), &mut ()).expect("the preset runs"))
    });
    group.finish();
}

criterion_group!(benches, paper);
criterion_main!(benches);
