//! The scenario's own loop sampled at the control period (`closed_loop`): against closed forms
//! worked by hand, against the continuous loop it tends to as the period shrinks, and against long
//! simulated runs on an ISO 8608 road.

mod common;

use magdamp_core::closed_loop::{dlyap, margins, van_loan, zoh, Discrete, SampledLoop};
use magdamp_core::control::{LqrConfig, PidConfig, SkyhookConfig};
use magdamp_core::linear::Complex;
use magdamp_core::road::{Iso8608Method, RoadSpec};
use magdamp_core::*;
use nalgebra::{DMatrix, DVector};

fn m1(v: f64) -> DMatrix<f64> {
    DMatrix::from_element(1, 1, v)
}

/// A 1-DOF velocity loop worked by hand: a mass `m` on a damper `c`, `m v̇ = −c v + F`, the force
/// `F = −K v_k` computed every `T` and held. With `α = c/m`, `φ = e^{−αT}` and
/// `γ = (1 − φ)/c`, the zero-order hold gives `v_{k+1} = φ v_k + γ F_k`, so
/// * the loop transfer is `L(z) = K γ / (z − φ)` and the closed-loop pole `z = φ − K γ`;
/// * `L` is real and negative only at `z = −1` (Nyquist): gain margin `(1 + φ)/(K γ)`;
/// * `|L| = 1` at `|e^{jθ} − φ| = K γ`, i.e. `cos θ = (1 + φ² − K²γ²)/(2φ)`, where the phase
///   margin is `180° − arg(e^{jθ} − φ)`;
/// * driven by a white force of intensity `S` (`E[w(t)w(s)] = S δ(t−s)`), the noise adds
///   `q = (S/m²)(1 − φ²)/(2α)` of variance per period and the stationary variance at the ticks
///   is `q / (1 − (φ − Kγ)²)`.
#[test]
fn one_degree_of_freedom_velocity_feedback_by_hand() {
    let (m, c, k, t, s): (f64, f64, f64, f64, f64) = (2.0, 6.0, 30.0, 0.05, 0.4);
    let alpha = c / m;
    let phi = (-alpha * t).exp();
    let gamma = (1.0 - phi) / c;
    let (ad, bd) = zoh(&m1(-alpha), &m1(1.0 / m), t);
    assert!((ad[(0, 0)] - phi).abs() < 1e-15);
    assert!((bd[(0, 0)] - gamma).abs() < 1e-15);

    let l = Discrete {
        a: m1(phi),
        b: m1(gamma),
        c: m1(k),
        d: m1(0.0),
        period: t,
    };
    let mg = margins(&l, 1e-3);
    let nyquist = 0.5 / t;
    let gm = mg.gain_margin.expect("a phase crossover at Nyquist");
    assert!((gm.frequency_hz - nyquist).abs() < 1e-12);
    assert!(
        (gm.margin - (1.0 + phi) / (k * gamma)).abs() < 1e-12,
        "{}",
        gm.margin
    );
    let cos = (1.0 + phi * phi - (k * gamma).powi(2)) / (2.0 * phi);
    let theta = cos.acos();
    let f_c = theta / (2.0 * std::f64::consts::PI * t);
    let want_pm = 180.0
        - (Complex::new(theta.cos(), theta.sin()) - phi)
            .arg()
            .to_degrees();
    let pm = mg.phase_margin.expect("a gain crossover");
    assert!(
        (pm.frequency_hz / f_c - 1.0).abs() < 1e-9,
        "{} vs {f_c}",
        pm.frequency_hz
    );
    assert!(
        (pm.margin - want_pm).abs() < 1e-7,
        "{} vs {want_pm}",
        pm.margin
    );

    // Closed loop and its stationary variance.
    let pole = phi - k * gamma;
    let (phi2, q) = van_loan(&m1(-alpha), &m1(s / (m * m)), t);
    assert!((phi2[(0, 0)] - phi).abs() < 1e-15);
    let q_hand = s / (m * m) * (1.0 - phi * phi) / (2.0 * alpha);
    assert!((q[(0, 0)] / q_hand - 1.0).abs() < 1e-12);
    let p = dlyap(&m1(pole), &q).unwrap();
    let want = q_hand / (1.0 - pole * pole);
    assert!(
        (p[(0, 0)] / want - 1.0).abs() < 1e-12,
        "{} vs {want}",
        p[(0, 0)]
    );
    assert!(dlyap(&m1(1.0), &q).is_none());
}

/// The paper's car with an ideal force actuator (no saturation within reach) and a controller.
fn force_mode(controller: ControllerSpec, period: f64) -> Scenario {
    let mut car = common::paper_car();
    car.driver.mode = DriveMode::Force;
    car.driver.max_force = 1e6;
    let mut s = common::sine_scenario(car, 0.0, 1.0, 1.0);
    s.controller = controller;
    s.control_period = period;
    s.sensors.velocity_filter = 0.0;
    s
}

fn pid(kp: f64, ki: f64, kd: f64, tf: f64) -> ControllerSpec {
    ControllerSpec::Pid(PidConfig {
        measure: PidMeasure::BodyDisplacement,
        setpoint: 0.0,
        kp,
        ki,
        kd,
        derivative_filter: tf,
        bias: 0.0,
        output_min: None,
        output_max: None,
    })
}

/// Each continuous eigenvalue has a sampled-loop pole `ln(z)/T` within `tol` of it (relative).
fn poles_match(discrete: &[Complex<f64>], continuous: &[Complex<f64>], tol: f64) {
    for l in continuous {
        let nearest = discrete
            .iter()
            .map(|s| (s - l).norm())
            .fold(f64::INFINITY, f64::min);
        assert!(
            nearest <= tol * l.norm(),
            "continuous pole {l} has no sampled pole near it ({nearest:.3e} away): {discrete:?}"
        );
    }
}

/// A PD in force mode with a fast tick is the continuous loop `F = −K_p x_s − K_d ẋ_s` (the
/// backward difference `(y_k − y_{k−1})/T` of `T_f = 0` tends to the derivative).
#[test]
fn fast_pd_tends_to_the_continuous_loop() {
    let (kp, kd) = (4000.0, 800.0);
    let s = force_mode(pid(kp, 0.0, kd, 0.0), 1e-5);
    let lp = SampledLoop::of(&s).unwrap();
    let ss = StateSpace::from_quarter_car(&s.quarter_car);
    let mut a = ss.a;
    for i in 0..4 {
        a[(i, 0)] -= ss.b[(i, 1)] * kp;
        a[(i, 2)] -= ss.b[(i, 1)] * kd;
    }
    let cont: Vec<_> = a.complex_eigenvalues().iter().copied().collect();
    poles_match(&lp.closed_loop_poles_s(), &cont, 2e-3);
}

/// Skyhook through the magnet (current mode), velocities from a backward difference at a fast
/// tick: the continuous loop with `−c_sky ẋ_s` added on the body, whatever the coil's force per
/// ampere (the mapping divides by it, the plant multiplies by it).
#[test]
fn fast_skyhook_through_the_magnet_tends_to_the_continuous_loop() {
    let c_sky = 3000.0;
    let mut s = force_mode(
        ControllerSpec::Skyhook(SkyhookConfig {
            sky_damping: c_sky,
            ground_damping: 0.0,
        }),
        1e-5,
    );
    s.quarter_car = common::paper_car();
    let lp = SampledLoop::of(&s).unwrap();
    assert!(lp.force_per_command > 0.0);
    let ss = StateSpace::from_quarter_car(&s.quarter_car);
    let mut a = ss.a;
    for i in 0..4 {
        a[(i, 2)] -= ss.b[(i, 1)] * c_sky;
    }
    let cont: Vec<_> = a.complex_eigenvalues().iter().copied().collect();
    poles_match(&lp.closed_loop_poles_s(), &cont, 2e-3);
}

/// LQR at a fast tick: the loop's poles are the design's `A − B K`.
#[test]
fn fast_lqr_tends_to_its_design() {
    let cfg = LqrConfig {
        acceleration_scale: Some(0.5),
        deflection_scale: Some(0.01),
        tire_load_scale: Some(2000.0),
        force_scale: 100.0,
    };
    let s = force_mode(ControllerSpec::Lqr(cfg), 1e-5);
    let lp = SampledLoop::of(&s).unwrap();
    let design =
        magdamp_core::control::lqr::design(&StateSpace::from_quarter_car(&s.quarter_car), &cfg)
            .unwrap();
    poles_match(&lp.closed_loop_poles_s(), &design.closed_loop, 2e-3);
}

/// With no feedback the covariance at the ticks is the continuous stationary covariance itself
/// (sampling a stationary process does not change its variance): the sampled computation (Van
/// Loan, discrete Lyapunov) must give the continuous Lyapunov answer to rounding.
#[test]
fn passive_loop_at_the_ticks_equals_the_continuous_answer() {
    let s = force_mode(ControllerSpec::Passive, 1e-3);
    let lp = SampledLoop::of(&s).unwrap();
    let (g, v, n_low) = (256e-6, 5.0, 0.05);
    let d = lp.iso8608_rms(g, v, n_low).unwrap();
    let c = StateSpace::from_quarter_car(&s.quarter_car)
        .iso8608_rms(g, v, n_low)
        .unwrap();
    for (what, a, b) in [
        ("body displacement", d.body_disp_m, c.body_disp_m),
        ("body acceleration", d.body_acc_m_s2, c.body_acc_m_s2),
        ("deflection", d.deflection_m, c.deflection_m),
        ("tyre load", d.tire_force_n, c.tire_force_n),
    ] {
        assert!(
            (a / b - 1.0).abs() < 1e-8,
            "{what}: sampled {a}, continuous {b}"
        );
    }
    assert_eq!(d.command, 0.0);
    assert!(lp.margins(0.01).is_none());
}

/// A controller with no linear form is refused, naming the key.
#[test]
fn constant_and_scheduled_have_no_loop() {
    let s = force_mode(ControllerSpec::Constant { value: 3.0 }, 1e-3);
    let e = SampledLoop::of(&s).unwrap_err().to_string();
    assert!(e.starts_with("controller.kind"), "{e}");
    assert!(e.contains("constant"), "{e}");
}

/// The step response of the sampled loop settles where the statics say: a road step of 1 m puts
/// the wheel at 1 m (the tyre carries no extra load) and, with the proportional force `−K_p x_s`
/// against the spring `k`, the body at `k/(k + K_p)`; the acceleration ends at 0.
#[test]
fn road_step_settles_on_the_road() {
    let s = force_mode(pid(4000.0, 0.0, 800.0, 5e-3), 1e-3);
    let cl = SampledLoop::of(&s).unwrap().closed();
    let x0 = DVector::zeros(cl.a.nrows());
    let y = cl.simulate(&x0, 200_000, |_| DVector::from_element(1, 1.0));
    let last = y.last().unwrap();
    let ss = StateSpace::from_quarter_car(&s.quarter_car);
    let k = -ss.a[(2, 0)] * s.quarter_car.vehicle.sprung_mass;
    let want = k / (k + 4000.0);
    assert!((last[0] - want).abs() < 1e-9, "{} vs {want}", last[0]);
    assert!(last[1].abs() < 1e-9);
    assert!(last[4].abs() < 1e-6, "tyre load {}", last[4]);
    assert!(
        (last[2] - (want - 1.0)).abs() < 1e-9,
        "deflection {}",
        last[2]
    );
}

/// `car` with `controller` on an ISO 8608 class C road at 5 m/s, `n_low` = 0.05 1/m: mean square
/// over `seeds` runs, as RMS (body displacement, acceleration, deflection, tyre load).
fn simulated(mut s: Scenario, seeds: u64, duration: f64) -> [f64; 4] {
    s.simulation.duration = duration;
    s.road = RoadSpec::Iso8608 {
        roughness: 256e-6,
        speed: 5.0,
        lower_cutoff: 0.05,
        method: Iso8608Method::FilteredNoise,
    };
    let mut ms = [0.0; 4];
    for seed in 1..=seeds {
        s.simulation.seed = seed;
        let sum = simulate(&s, &mut ()).expect("the run");
        let w = &sum.whole;
        for (acc, rms) in ms.iter_mut().zip([
            w.body_disp_m.rms,
            w.body_acc_m_s2.rms,
            w.deflection_m.rms,
            w.tire_force_n.rms,
        ]) {
            *acc += rms * rms / seeds as f64;
        }
    }
    ms.map(f64::sqrt)
}

/// Six 200-s runs (1200 s of road) of a PID with a filtered derivative in force mode, sampled at
/// 1 ms, against the Lyapunov answer of its sampled loop: within 3 % (one standard error of the
/// runs' RMS is about 2 %).
#[test]
fn pid_loop_rms_matches_long_runs_within_3_percent() {
    let s = force_mode(pid(3000.0, 0.0, 1500.0, 5e-3), 1e-3);
    let lin = SampledLoop::of(&s)
        .unwrap()
        .iso8608_rms(256e-6, 5.0, 0.05)
        .unwrap();
    let sim = simulated(s, 6, 200.0);
    for (what, l, r) in [
        ("body displacement", lin.body_disp_m, sim[0]),
        ("body acceleration", lin.body_acc_m_s2, sim[1]),
        ("deflection", lin.deflection_m, sim[2]),
        ("tyre load", lin.tire_force_n, sim[3]),
    ] {
        let err = (l / r - 1.0).abs();
        assert!(
            err < 0.03,
            "{what}: Lyapunov {l:.6e}, simulated {r:.6e} ({:.2} %)",
            100.0 * err
        );
    }
}

/// The component at `f` of a recorded signal over the rows, `(2/N) Σ y_k e^{−j2πf t_k}`.
fn fundamental(rows: &[Row], f: f64, y: impl Fn(&Row) -> f64) -> Complex<f64> {
    let w = 2.0 * std::f64::consts::PI * f;
    let sum: Complex<f64> = rows
        .iter()
        .map(|r| Complex::new(0.0, -w * r.t_s).exp() * y(r))
        .sum();
    sum * (2.0 / rows.len() as f64)
}

/// The closed loop's response to a sine road, against a simulated run: a PID with a filtered
/// derivative and one tick of sensor latency at a slow 4 ms tick (so the hold's delay and the
/// latency matter), on a 1 mm sine at 1.5 Hz and 7 Hz. The run's component at the road frequency,
/// over whole cycles once the start has died away, must match within 0.5 %.
#[test]
fn road_response_matches_a_simulated_sine_run() {
    let mut s = force_mode(pid(6000.0, 0.0, 1500.0, 8e-3), 4e-3);
    s.sensors.latency_ticks = 1;
    let lp = SampledLoop::of(&s).unwrap();
    let slowest = lp
        .closed_loop_poles_s()
        .iter()
        .map(|p| -p.re)
        .fold(f64::INFINITY, f64::min);
    assert!(slowest > 0.0, "the loop must be stable");
    let settle = (12.0 / slowest).ceil();
    for f in [1.5f64, 7.0] {
        let cycles = (20.0 * f).round();
        let mut run = s.clone();
        run.road = RoadSpec::Sine(magdamp_core::road::SineWave {
            amplitude: 1e-3,
            frequency: f,
        });
        run.simulation.duration = settle + cycles / f;
        let mut ts = TimeSeries::default();
        simulate(&run, &mut ts).unwrap();
        let keep: Vec<Row> = ts
            .rows
            .iter()
            .filter(|r| r.t_s >= settle - 1e-9 && r.t_s < run.simulation.duration - 1e-6)
            .copied()
            .collect();
        let road = fundamental(&keep, f, |r| r.road_m);
        let h = lp.road_response(f).unwrap();
        for (what, k, get) in [
            (
                "body displacement",
                0,
                (|r: &Row| r.body_disp_m) as fn(&Row) -> f64,
            ),
            ("body acceleration", 1, |r: &Row| r.body_acc_m_s2),
            ("deflection", 2, |r: &Row| r.deflection_m),
            ("tyre load", 4, |r: &Row| r.tire_force_n),
        ] {
            let sim = fundamental(&keep, f, get) / road;
            let err = (sim - h[k]).norm() / h[k].norm();
            assert!(
                err < 5e-3,
                "{what} at {f} Hz: loop {:.5e}∠{:.2}°, run {:.5e}∠{:.2}° ({:.3} %)",
                h[k].norm(),
                h[k].arg().to_degrees(),
                sim.norm(),
                sim.arg().to_degrees(),
                100.0 * err
            );
        }
    }
}

#[test]
fn unwrapped_phase_has_no_jumps() {
    let wrapped = [170.0, -175.0, -160.0, 179.0, -179.0];
    let u = magdamp_core::closed_loop::unwrap_degrees(&wrapped);
    assert_eq!(u, vec![170.0, 185.0, 200.0, 179.0, 181.0]);
}
