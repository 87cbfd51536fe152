//! The stepper's many-step call against stepping one step at a time: the same state, bit for
//! bit, and, for a state that stops being finite, the same failing step and variable.

mod common;

use magdamp_core::road::Excitation;
use magdamp_core::*;

/// Flat for `flat` samples, then a road of `height` metres.
struct Cliff {
    k: usize,
    flat: usize,
    height: f64,
}

impl Excitation for Cliff {
    fn next_sample(&mut self) -> f64 {
        self.k += 1;
        if self.k > self.flat {
            self.height
        } else {
            0.0
        }
    }
}

fn stepper(flat: usize, height: f64) -> Stepper<Cliff> {
    let car = common::paper_car();
    car.validate().unwrap();
    let road = Cliff { k: 0, flat, height };
    Stepper::new(car.plant(), road, 1e-4)
}

fn bits(s: &State) -> [u64; 5] {
    [
        s.body_disp.to_bits(),
        s.wheel_disp.to_bits(),
        s.body_vel.to_bits(),
        s.wheel_vel.to_bits(),
        s.current.to_bits(),
    ]
}

#[test]
fn many_steps_at_once_are_the_steps_one_at_a_time() {
    // A 5 cm step in the road after 3 ms, then 100 steps at once (several blocks, one cut short).
    let mut once = stepper(30, 0.05);
    let mut each = stepper(30, 0.05);
    once.step_n(3.0, 101).unwrap();
    for _ in 0..101 {
        each.step(3.0).unwrap();
    }
    assert_eq!(once.steps(), 101);
    assert_eq!(bits(once.state()), bits(each.state()));
    assert_eq!(once.road_now().to_bits(), each.road_now().to_bits());
}

#[test]
fn a_state_that_stops_being_finite_fails_at_the_same_step() {
    // A road of 1e307 m from sample `flat` on: the tyre force overflows in that step, at every
    // place in a block of steps.
    for flat in 20..60 {
        let mut once = stepper(flat, 1e307);
        let mut each = stepper(flat, 1e307);
        let got = once.step_n(0.0, 200).unwrap_err();
        let expected = (0..200).find_map(|_| each.step(0.0).err()).unwrap();
        let (
            ModelError::NonFinite {
                time_s: t1,
                variable: v1,
            },
            ModelError::NonFinite {
                time_s: t2,
                variable: v2,
            },
        ) = (&got, &expected)
        else {
            panic!("expected non-finite states, got {got:?} and {expected:?}");
        };
        assert_eq!(
            (t1.to_bits(), v1),
            (t2.to_bits(), v2),
            "road from sample {flat}"
        );
        assert_eq!(once.steps(), each.steps());
        assert!(once.steps() < 200, "{}", once.steps());
        assert_eq!(bits(once.state()), bits(each.state()));
    }
}
