//! Several runs stepped together, one run per SIMD lane (MODEL.md §9, §13 for each lane).
//!
//! Runs that share the plant and the timing (step, control period, output step, duration,
//! window) — the seeds of one sweep point, or the points of a sweep over controller or road
//! settings — differ only in their state, road, sensors and controller. [`simulate_lanes`] runs up
//! to [`LANES`] of them side by side: the control ticks, the sensors, the controllers and the
//! recorded rows stay scalar, lane by lane, through the very code [`crate::Simulation`] runs;
//! between events the RK4 steps of all lanes go through one loop over the lanes whose body is
//! [`Plant::step_as`] itself, which the compiler turns into vector instructions (AVX-512 or AVX2
//! when the CPU has them, chosen at run time; SSE2 otherwise).
//!
//! Each lane's numbers are the scalar engine's, bit for bit: a vector instruction rounds each
//! lane exactly as its scalar form does (IEEE 754 add, multiply, divide; compares and selects
//! are exact), and Rust never fuses a multiply and an add unless told to. A lane whose state
//! stops being finite, or whose controller fails, ends with its error; the others run on.

use crate::error::{ModelError, Result};
use crate::metrics::Summary;
use crate::quarter_car::{Kernel, Plant, State, StepInput};
use crate::sim::{Scenario, Simulation};

/// Runs stepped together at most.
pub const LANES: usize = 8;

/// Which instruction set the lane loop uses on this CPU: `"avx512"`, `"avx2"` or `"sse2"`.
pub fn instruction_set() -> &'static str {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx512f") {
            return "avx512";
        }
        if std::arch::is_x86_feature_detected!("avx2") {
            return "avx2";
        }
    }
    "sse2"
}

/// Whether two scenarios can share lanes: the same plant and the same timing.
pub fn compatible(a: &Scenario, b: &Scenario) -> bool {
    let (s, t) = (&a.simulation, &b.simulation);
    a.quarter_car == b.quarter_car
        && s.duration == t.duration
        && s.step == t.step
        && s.output_step == t.output_step
        && s.window == t.window
        && a.control_period == b.control_period
}

/// Runs every scenario to the end, metrics only, and returns their summaries in order: the same
/// results as [`crate::simulate`]`(s, &mut ())` for each. Consecutive [`compatible`] scenarios
/// are stepped together, [`LANES`] at a time.
pub fn simulate_lanes(scenarios: &[Scenario]) -> Vec<Result<Summary>> {
    let mut out = Vec::with_capacity(scenarios.len());
    let mut start = 0;
    while start < scenarios.len() {
        let mut end = start + 1;
        while end < scenarios.len()
            && end - start < LANES
            && compatible(&scenarios[start], &scenarios[end])
        {
            end += 1;
        }
        out.extend(run_group(&scenarios[start..end]));
        start = end;
    }
    out
}

/// One lane: its run, and how it ended if it has.
struct Lane {
    sim: Simulation,
    failed: Option<ModelError>,
}

/// Runs compatible scenarios (at most [`LANES`]) side by side.
fn run_group(group: &[Scenario]) -> Vec<Result<Summary>> {
    if let [alone] = group {
        // One run has no lanes to share: the scalar loop is faster than one lane of eight.
        return vec![crate::simulate(alone, &mut ())];
    }
    let mut results: Vec<Option<Result<Summary>>> = Vec::with_capacity(group.len());
    let mut lanes = Vec::with_capacity(group.len());
    let mut slots = Vec::with_capacity(group.len());
    for (i, s) in group.iter().enumerate() {
        match Simulation::new(s) {
            Ok(sim) => {
                lanes.push(Lane { sim, failed: None });
                slots.push(i);
                results.push(None);
            }
            Err(e) => results.push(Some(Err(e))),
        }
    }
    if !lanes.is_empty() {
        // Deterministic roads (sine, bump, …) do not depend on the seed: lanes on the same one
        // share its samples, taken once.
        let first = &group[slots[0]].road;
        let shared_road =
            first.deterministic_at(0.0).is_some() && slots.iter().all(|&i| group[i].road == *first);
        run_lanes(&mut lanes, shared_road);
        for (lane, i) in lanes.into_iter().zip(slots) {
            results[i] = Some(match lane.failed {
                Some(e) => Err(e),
                None => lane.sim.summary().checked(),
            });
        }
    }
    results
        .into_iter()
        .map(|r| r.unwrap_or_else(|| unreachable!("every lane has a result")))
        .collect()
}

/// [`Simulation::run`] for every lane at once: the same events at the same steps (the lanes share
/// the timing), the quiet steps between them in [`step_block`].
fn run_lanes(lanes: &mut [Lane], shared_road: bool) {
    let timing = lanes[0].sim.timing();
    let steps = timing.steps;
    let (mut to_control, mut to_output) = (0usize, 0usize);
    loop {
        let k = lanes[0].sim.stepper().steps() as usize;
        let last = k >= steps;
        if !last && to_control == 0 {
            to_control = timing.per_control;
            for lane in lanes.iter_mut().filter(|l| l.failed.is_none()) {
                if let Err(e) = lane.sim.tick() {
                    lane.failed = Some(e);
                }
            }
        }
        if to_output == 0 {
            to_output = timing.per_output;
            for lane in lanes.iter_mut().filter(|l| l.failed.is_none()) {
                lane.sim.record_metrics();
            }
        }
        to_control = to_control.wrapping_sub(1);
        to_output = to_output.wrapping_sub(1);
        if last || lanes.iter().all(|l| l.failed.is_some()) {
            break;
        }
        let quiet = to_control.min(to_output).min(steps - 1 - k);
        step_block(lanes, quiet + 1, shared_road);
        to_control = to_control.wrapping_sub(quiet);
        to_output = to_output.wrapping_sub(quiet);
    }
}

/// The lanes' states, structure of arrays (`y[j][lane]`, `j` as in [`State`]).
type Soa = [[f64; LANES]; 5];

/// `n` RK4 steps of every lane that has not failed, each with its held command and its road.
fn step_block(lanes: &mut [Lane], n: usize, shared_road: bool) {
    let kernel = lanes[0].sim.stepper().plant().kernel();
    let h = lanes[0].sim.stepper().step_size();
    let mut y: Soa = [[0.0; LANES]; 5];
    let mut road = [0.0; LANES];
    let mut command = [0.0; LANES];
    for (l, lane) in lanes.iter().enumerate() {
        let s = lane.sim.stepper().state();
        [y[0][l], y[1][l], y[2][l], y[3][l], y[4][l]] = [
            s.body_disp,
            s.wheel_disp,
            s.body_vel,
            s.wheel_vel,
            s.current,
        ];
        road[l] = lane.sim.stepper().road_now();
        command[l] = lane.sim.command();
    }
    let live = lanes.len();
    let k0 = lanes[0].sim.stepper().steps();
    for i in 0..n {
        let mut next = road;
        if shared_road {
            let r = lanes[0].sim.stepper_mut().next_road_sample();
            next[..live].fill(r);
        } else {
            for (l, lane) in lanes.iter_mut().enumerate() {
                if lane.failed.is_none() {
                    next[l] = lane.sim.stepper_mut().next_road_sample();
                }
            }
        }
        let plant = lanes[0].sim.stepper().plant();
        step_all(plant, kernel, &mut y, &road, &next, &command, h);
        road = next;
        // A sum of finite values is finite: one test for the usual case (as State::non_finite).
        let k = k0 + i as u64 + 1;
        for (l, lane) in lanes.iter_mut().enumerate() {
            let sum = y[0][l] + y[1][l] + y[2][l] + y[3][l] + y[4][l];
            if sum.is_finite() || lane.failed.is_some() {
                continue;
            }
            let state = lane_state(&y, l);
            if let Some(variable) = state.non_finite() {
                lane.failed = Some(ModelError::NonFinite {
                    time_s: k as f64 * h,
                    variable,
                });
            }
        }
    }
    for (l, lane) in lanes.iter_mut().enumerate() {
        let state = lane_state(&y, l);
        lane.sim
            .stepper_mut()
            .set_after_steps(state, road[l], n as u64);
    }
}

fn lane_state(y: &Soa, l: usize) -> State {
    State {
        body_disp: y[0][l],
        wheel_disp: y[1][l],
        body_vel: y[2][l],
        wheel_vel: y[3][l],
        current: y[4][l],
    }
}

/// One RK4 step of every lane, with the loop over the lanes compiled for the widest vectors the
/// CPU has.
fn step_all(
    plant: &Plant,
    kernel: Kernel,
    y: &mut Soa,
    start: &[f64; LANES],
    end: &[f64; LANES],
    command: &[f64; LANES],
    h: f64,
) {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx512f") {
            // SAFETY: the CPU has AVX-512F, checked just above.
            return unsafe { step_all_avx512(plant, kernel, y, start, end, command, h) };
        }
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has AVX2, checked just above.
            return unsafe { step_all_avx2(plant, kernel, y, start, end, command, h) };
        }
    }
    step_all_generic(plant, kernel, y, start, end, command, h)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
unsafe fn step_all_avx512(
    plant: &Plant,
    kernel: Kernel,
    y: &mut Soa,
    start: &[f64; LANES],
    end: &[f64; LANES],
    command: &[f64; LANES],
    h: f64,
) {
    step_all_generic(plant, kernel, y, start, end, command, h)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn step_all_avx2(
    plant: &Plant,
    kernel: Kernel,
    y: &mut Soa,
    start: &[f64; LANES],
    end: &[f64; LANES],
    command: &[f64; LANES],
    h: f64,
) {
    step_all_generic(plant, kernel, y, start, end, command, h)
}

/// The kernel is matched once, so each arm's loop over the lanes holds one straight-line step.
#[inline(always)]
fn step_all_generic(
    plant: &Plant,
    kernel: Kernel,
    y: &mut Soa,
    start: &[f64; LANES],
    end: &[f64; LANES],
    command: &[f64; LANES],
    h: f64,
) {
    match kernel {
        Kernel::Current => lanes_as(plant, Kernel::Current, y, start, end, command, h),
        Kernel::CurrentLag => lanes_as(plant, Kernel::CurrentLag, y, start, end, command, h),
        Kernel::Voltage => lanes_as(plant, Kernel::Voltage, y, start, end, command, h),
        Kernel::Force => lanes_as(plant, Kernel::Force, y, start, end, command, h),
    }
}

#[inline(always)]
fn lanes_as(
    plant: &Plant,
    kernel: Kernel,
    y: &mut Soa,
    start: &[f64; LANES],
    end: &[f64; LANES],
    command: &[f64; LANES],
    h: f64,
) {
    for l in 0..LANES {
        let mut state = lane_state(y, l);
        let input = StepInput {
            road_start: start[l],
            road_end: end[l],
            command: command[l],
        };
        plant.step_as(kernel, &mut state, &input, h);
        [y[0][l], y[1][l], y[2][l], y[3][l], y[4][l]] = [
            state.body_disp,
            state.wheel_disp,
            state.body_vel,
            state.wheel_vel,
            state.current,
        ];
    }
}
