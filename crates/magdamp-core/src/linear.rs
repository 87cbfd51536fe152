//! The linearised quarter car (MODEL.md §4): state space about the static point, its
//! eigenvalues and frequency response.
//!
//! State `X = [x_s, x_u, ẋ_s, ẋ_u]`, input `U = [x_t, F_act]`, output
//! `Y = [ẍ_s, δ, v, k_t (x_t − x_u)]`, with `k = k_s + ∂F_m/∂z (z0, 0)` (the magnet's negative
//! stiffness included) and the linear damping `c` only.

use crate::quarter_car::QuarterCar;
pub use nalgebra::Complex;
use nalgebra::{Matrix4, Matrix4x2};

/// `Ẋ = A X + B U`, `Y = C X + D U`.
#[derive(Clone, Debug, PartialEq)]
pub struct StateSpace {
    /// State matrix.
    pub a: Matrix4<f64>,
    /// Input matrix.
    pub b: Matrix4x2<f64>,
    /// Output matrix.
    pub c: Matrix4<f64>,
    /// Feedthrough matrix.
    pub d: Matrix4x2<f64>,
}

impl StateSpace {
    /// Linearises `qc` about its zero-current static point.
    pub fn from_quarter_car(qc: &QuarterCar) -> StateSpace {
        let ms = qc.vehicle.sprung_mass;
        let mu = qc.vehicle.unsprung_mass;
        let kt = qc.vehicle.tire_stiffness;
        let magnet = if qc.has_magnet() {
            qc.magnet.dforce_dz(qc.magnet.static_gap, 0.0)
        } else {
            0.0
        };
        let k = qc.effective_spring() + magnet;
        let c = qc.damper.linear;
        #[rustfmt::skip]
        let a = Matrix4::new(
            0.0,      0.0,            1.0,     0.0,
            0.0,      0.0,            0.0,     1.0,
            -k / ms,  k / ms,         -c / ms, c / ms,
            k / mu,   -(k + kt) / mu, c / mu,  -c / mu,
        );
        #[rustfmt::skip]
        let b = Matrix4x2::new(
            0.0,     0.0,
            0.0,     0.0,
            0.0,     1.0 / ms,
            kt / mu, -1.0 / mu,
        );
        #[rustfmt::skip]
        let cm = Matrix4::new(
            -k / ms, k / ms, -c / ms, c / ms,
            1.0,     -1.0,   0.0,     0.0,
            0.0,     0.0,    1.0,     -1.0,
            0.0,     -kt,    0.0,     0.0,
        );
        #[rustfmt::skip]
        let d = Matrix4x2::new(
            0.0, 1.0 / ms,
            0.0, 0.0,
            0.0, 0.0,
            kt,  0.0,
        );
        StateSpace { a, b, c: cm, d }
    }

    /// Eigenvalues of `A`, rad/s.
    pub fn eigenvalues(&self) -> Vec<Complex<f64>> {
        self.a.complex_eigenvalues().iter().copied().collect()
    }

    /// `H(j 2π f) = C (j 2π f I − A)⁻¹ B + D`: rows are outputs, columns inputs. `None` at a pole.
    pub fn frequency_response(&self, frequency_hz: f64) -> Option<Matrix4x2<Complex<f64>>> {
        let s = Complex::new(0.0, 2.0 * std::f64::consts::PI * frequency_hz);
        let a = self.a.map(|v| Complex::new(v, 0.0));
        let m = Matrix4::<Complex<f64>>::identity() * s - a;
        let x = m.lu().solve(&self.b.map(|v| Complex::new(v, 0.0)))?;
        Some(self.c.map(|v| Complex::new(v, 0.0)) * x + self.d.map(|v| Complex::new(v, 0.0)))
    }
}
