//! The virtual rig: the core model (`Plant::step`, the scenario's road as the shaker, the
//! scenario's sensor chain) standing in for the shaker, the damper and the laser. There is no
//! second copy of the physics here: the rig steps the same `Plant` as `magdamp run`.

use super::{Reading, Sensor};
use crate::driver::CoilDriver;
use crate::error::{BenchError, Result};
use crate::laser::Laser;
use magdamp_core::road::{Excitation, RoadGenerator};
use magdamp_core::sensors::{Sensors, Truth};
use magdamp_core::{Plant, Row, Scenario, State, StepInput};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// What the rig and its driver share: the command applied to the coil and the coil current.
#[derive(Debug, Default)]
struct Coil {
    command: AtomicU64,
    current: AtomicU64,
}

/// The model as the rig, sampled by the loop.
pub struct VirtualRig {
    plant: Plant,
    state: State,
    road: RoadGenerator,
    road_now: f64,
    sensors: Sensors,
    laser: Laser,
    h: f64,
    steps_per_sample: usize,
    /// Steps taken so far.
    k: usize,
    coil: Arc<Coil>,
}

/// The virtual rig's driver: applies the command to the rig's coil.
pub struct VirtualDriver {
    coil: Arc<Coil>,
    round_trip: Duration,
    sink: bool,
}

impl VirtualRig {
    /// The rig of `scenario` sampled every `sample_period` seconds through `laser`, and its
    /// driver (simulated link time `round_trip`, s).
    pub fn new(
        scenario: &Scenario,
        duration: f64,
        sample_period: f64,
        laser: &Laser,
        round_trip: f64,
    ) -> Result<(VirtualRig, VirtualDriver)> {
        scenario.validate()?;
        let s = &scenario.simulation;
        let mut road = scenario.road.generator(s.step, duration, s.seed)?;
        let steps_per_sample = (sample_period / s.step).round() as usize;
        let coil = Arc::new(Coil::default());
        let rig = VirtualRig {
            plant: scenario.quarter_car.plant(),
            state: State::default(),
            road_now: road.next_sample(),
            road,
            sensors: Sensors::new(scenario.sensors.clone(), sample_period, s.seed),
            laser: laser.clone(),
            h: s.step,
            steps_per_sample,
            k: 0,
            coil: coil.clone(),
        };
        let driver = VirtualDriver {
            coil,
            round_trip: Duration::from_secs_f64(round_trip.max(0.0)),
            sink: false,
        };
        Ok((rig, driver))
    }

    fn command(&self) -> f64 {
        f64::from_bits(self.coil.command.load(Ordering::Acquire))
    }

    fn time(&self) -> f64 {
        self.k as f64 * self.h
    }

    /// Steps the model to sample `n`.
    fn advance_to(&mut self, n: u64) -> Result<()> {
        let target = n as usize * self.steps_per_sample;
        while self.k < target {
            let road_next = self.road.next_sample();
            let input = StepInput {
                road_start: self.road_now,
                road_end: road_next,
                command: self.command(),
            };
            self.plant.step(&mut self.state, &input, self.h);
            self.road_now = road_next;
            self.k += 1;
            if let Some(variable) = self.state.non_finite() {
                return Err(BenchError::Model(magdamp_core::ModelError::NonFinite {
                    time_s: self.time(),
                    variable,
                }));
            }
        }
        let e = self
            .plant
            .evaluate(&self.state, self.road_now, self.command());
        self.coil
            .current
            .store(e.coil_current.to_bits(), Ordering::Release);
        Ok(())
    }
}

impl Sensor for VirtualRig {
    fn describe(&self) -> String {
        format!(
            "virtual rig (the scenario's model, laser {})",
            self.laser.model
        )
    }

    fn start(&mut self, _period: f64) -> Result<()> {
        Ok(())
    }

    fn sample(&mut self, n: u64, _give_up: Instant) -> Result<Option<Reading>> {
        self.advance_to(n)?;
        let e = self
            .plant
            .evaluate(&self.state, self.road_now, self.command());
        let m = self.sensors.measure(&Truth {
            time: self.time(),
            body_disp: self.state.body_disp,
            wheel_disp: self.state.wheel_disp,
            road: self.road_now,
            body_acc: e.body_acc,
        });
        Ok(Some(Reading {
            volts: self.laser.volts(m.body_disp),
            road: Some(self.road_now),
        }))
    }

    fn truth(&self) -> Option<Row> {
        // The loop fills in what the controller asked for.
        Some(Row::at(
            &self.plant,
            self.time(),
            self.road_now,
            &self.state,
            self.command(),
            0.0,
        ))
    }
}

impl VirtualDriver {
    /// A driver connected to nothing (a dry run with a real or replayed sensor): it takes every
    /// command, after `round_trip` seconds, and reads back no current.
    pub fn sink(round_trip: f64) -> VirtualDriver {
        let coil = Coil::default();
        coil.current.store(f64::NAN.to_bits(), Ordering::Release);
        VirtualDriver {
            coil: Arc::new(coil),
            round_trip: Duration::from_secs_f64(round_trip.max(0.0)),
            sink: true,
        }
    }
}

impl CoilDriver for VirtualDriver {
    fn describe(&self) -> String {
        if self.sink {
            "none (dry run: commands go nowhere)".into()
        } else {
            "virtual rig's coil".into()
        }
    }

    fn start(&mut self) -> Result<()> {
        self.coil.command.store(0f64.to_bits(), Ordering::Release);
        Ok(())
    }

    fn send(&mut self, command: f64) -> Result<Option<f64>> {
        if !self.round_trip.is_zero() {
            std::thread::sleep(self.round_trip);
        }
        self.coil
            .command
            .store(command.to_bits(), Ordering::Release);
        Ok(Some(f64::from_bits(
            self.coil.current.load(Ordering::Acquire),
        )))
    }

    fn shutdown(&mut self) -> Result<()> {
        self.send(0.0).map(|_| ())
    }
}
