//! The paper's "intelligent" voltage selection (§5, Fig. 17): the control program discriminates the
//! vibration amplitude and picks a constant coil command from a few levels (the bench used 12, 18
//! and 24 V and found −18 V best for small, smooth vibration).
//!
//! Here: the amplitude is the largest `|y|` of the measured signal (body displacement or
//! deflection) over the last `window` seconds of control ticks; with thresholds
//! `a_1 < a_2 < … < a_n` and levels `u_0, …, u_n`, the command is `u_j` where `j` is the number of
//! thresholds the amplitude reaches (`amplitude ≥ a_j`). The paper gives neither the amplitudes nor
//! the rule; this is the simplest reading of its block diagram.

use super::pid::PidMeasure;
use super::Controller;
use crate::error::{finite, positive, ModelError, Result};
use crate::sensors::Measurement;
use std::collections::VecDeque;

/// Parameters of the amplitude-scheduled constant command.
#[derive(Clone, Debug, PartialEq)]
pub struct ScheduledConfig {
    /// The measured signal whose amplitude selects the level.
    pub measure: PidMeasure,
    /// Length of the amplitude window, s.
    pub window: f64,
    /// Amplitude thresholds, m, strictly increasing.
    pub thresholds: Vec<f64>,
    /// Commands (driver unit), one more than thresholds.
    pub levels: Vec<f64>,
}

impl ScheduledConfig {
    pub(crate) fn validate(&self) -> Result<()> {
        positive("controller.window", self.window)?;
        for t in &self.thresholds {
            positive("controller.thresholds", *t)?;
        }
        if self.thresholds.windows(2).any(|w| w[1] <= w[0]) {
            return Err(ModelError::Unsupported {
                key: "controller.thresholds",
                reason: "must be strictly increasing".into(),
            });
        }
        for l in &self.levels {
            finite("controller.levels", *l)?;
        }
        if self.levels.len() != self.thresholds.len() + 1 {
            return Err(ModelError::Unsupported {
                key: "controller.levels",
                reason: format!(
                    "{} levels given for {} thresholds; give one more level than thresholds",
                    self.levels.len(),
                    self.thresholds.len()
                ),
            });
        }
        Ok(())
    }
}

/// The scheduled controller: a sliding-window maximum of `|y|` (monotonic queue) and a lookup.
#[derive(Clone, Debug)]
pub struct ScheduledController {
    config: ScheduledConfig,
    ticks: usize,
    tick: usize,
    /// (tick, |y|) with |y| decreasing from front to back.
    queue: VecDeque<(usize, f64)>,
}

impl ScheduledController {
    /// Run every `period` seconds.
    pub fn new(config: ScheduledConfig, period: f64) -> Result<Self> {
        config.validate()?;
        let ticks = ((config.window / period).round() as usize).max(1);
        Ok(ScheduledController {
            config,
            ticks,
            tick: 0,
            queue: VecDeque::with_capacity(ticks + 1),
        })
    }

    /// The amplitude over the window including `y`, and the level it selects.
    pub fn step(&mut self, y: f64) -> f64 {
        let a = y.abs();
        while self.queue.back().is_some_and(|&(_, v)| v <= a) {
            self.queue.pop_back();
        }
        self.queue.push_back((self.tick, a));
        while self
            .queue
            .front()
            .is_some_and(|&(t, _)| t + self.ticks <= self.tick)
        {
            self.queue.pop_front();
        }
        self.tick += 1;
        let amplitude = self.queue.front().map_or(0.0, |&(_, v)| v);
        let j = self
            .config
            .thresholds
            .iter()
            .take_while(|&&t| amplitude >= t)
            .count();
        self.config.levels[j]
    }
}

impl Controller for ScheduledController {
    fn update(&mut self, m: &Measurement) -> f64 {
        let y = match self.config.measure {
            PidMeasure::BodyDisplacement => m.body_disp,
            PidMeasure::Deflection => m.deflection,
        };
        self.step(y)
    }

    fn reset(&mut self) {
        self.tick = 0;
        self.queue.clear();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn config() -> ScheduledConfig {
        ScheduledConfig {
            measure: PidMeasure::BodyDisplacement,
            window: 0.003, // 3 ticks at 1 ms
            thresholds: vec![1e-3, 2e-3],
            levels: vec![12.0, 18.0, 24.0],
        }
    }

    #[test]
    fn window_maximum_selects_levels() {
        let mut c = ScheduledController::new(config(), 1e-3).unwrap();
        // |y|: 0.5, 2.5, 0.1, 0.1, 0.1, 1.0 (mm); window of 3: max 0.5, 2.5, 2.5, 2.5, 0.1, 1.0
        let ys = [0.5e-3, -2.5e-3, 0.1e-3, 0.1e-3, 0.1e-3, 1.0e-3];
        let got: Vec<f64> = ys.iter().map(|y| c.step(*y)).collect();
        assert_eq!(got, vec![12.0, 24.0, 24.0, 24.0, 12.0, 18.0]);
    }

    #[test]
    fn levels_must_match_thresholds() {
        let mut c = config();
        c.levels.pop();
        assert!(ScheduledController::new(c, 1e-3).is_err());
        let mut c = config();
        c.thresholds = vec![2e-3, 1e-3];
        assert!(ScheduledController::new(c, 1e-3).is_err());
    }
}
