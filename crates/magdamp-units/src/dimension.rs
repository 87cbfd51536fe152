//! Physical dimensions as exponent vectors over the SI base dimensions.

use std::fmt;

/// Exponents of the SI base dimensions `[m, kg, s, A, K, mol, cd]`.
///
/// `Dimension([1, 1, -2, 0, 0, 0, 0])` is kg·m/s², i.e. a force. Dimensions
/// are combined with [`mul`](Dimension::mul), [`div`](Dimension::div) and
/// [`powi`](Dimension::powi) (also available as the `*` and `/` operators),
/// which are `const fn` so derived constants can be built at compile time.
///
/// `Display` prints the SI base-unit form, e.g. `kg*m/s^2` for a force and
/// `1` for a dimensionless quantity; that string parses back with
/// [`parse_unit`](crate::parse_unit) to the same dimension with scale 1.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub struct Dimension(pub [i8; 7]);

/// Index of each base dimension in [`Dimension::0`](Dimension).
const M: usize = 0;
const KG: usize = 1;
const S: usize = 2;
const A: usize = 3;
const K: usize = 4;
const MOL: usize = 5;
const CD: usize = 6;

/// Base-unit symbols in array order.
const SYMBOLS: [&str; 7] = ["m", "kg", "s", "A", "K", "mol", "cd"];
/// Order in which base units are printed (kg before m, as in "kg*m/s^2").
const DISPLAY_ORDER: [usize; 7] = [KG, M, S, A, K, MOL, CD];

/// Shorthand for dimensions that only involve m, kg, s and A.
const fn d(m: i8, kg: i8, s: i8, a: i8) -> Dimension {
    Dimension([m, kg, s, a, 0, 0, 0])
}

impl Dimension {
    /// Dimensionless (all exponents zero), printed as `1`.
    pub const NONE: Dimension = Dimension([0; 7]);
    /// Length, m.
    pub const LENGTH: Dimension = d(1, 0, 0, 0);
    /// Mass, kg.
    pub const MASS: Dimension = d(0, 1, 0, 0);
    /// Time, s.
    pub const TIME: Dimension = d(0, 0, 1, 0);
    /// Electric current, A.
    pub const CURRENT: Dimension = d(0, 0, 0, 1);
    /// Thermodynamic temperature, K.
    pub const TEMPERATURE: Dimension = Dimension([0, 0, 0, 0, 1, 0, 0]);
    /// Amount of substance, mol.
    pub const AMOUNT: Dimension = Dimension([0, 0, 0, 0, 0, 1, 0]);
    /// Luminous intensity, cd.
    pub const LUMINOUS_INTENSITY: Dimension = Dimension([0, 0, 0, 0, 0, 0, 1]);

    /// Area, m².
    pub const AREA: Dimension = d(2, 0, 0, 0);
    /// Volume, m³.
    pub const VOLUME: Dimension = d(3, 0, 0, 0);
    /// Velocity, m/s.
    pub const VELOCITY: Dimension = d(1, 0, -1, 0);
    /// Acceleration, m/s².
    pub const ACCELERATION: Dimension = d(1, 0, -2, 0);
    /// Force, N = kg·m/s².
    pub const FORCE: Dimension = d(1, 1, -2, 0);
    /// Stiffness (spring rate), N/m = kg/s².
    pub const STIFFNESS: Dimension = d(0, 1, -2, 0);
    /// Linear damping coefficient, N·s/m = kg/s.
    pub const DAMPING: Dimension = d(0, 1, -1, 0);
    /// Quadratic damping coefficient, N·s²/m² = kg/m.
    pub const QUADRATIC_DAMPING: Dimension = d(-1, 1, 0, 0);
    /// Mass density, kg/m³.
    pub const DENSITY: Dimension = d(-3, 1, 0, 0);
    /// Pressure or stress, Pa = kg/(m·s²).
    pub const PRESSURE: Dimension = d(-1, 1, -2, 0);
    /// Energy (or torque), J = kg·m²/s².
    pub const ENERGY: Dimension = d(2, 1, -2, 0);
    /// Power, W = kg·m²/s³.
    pub const POWER: Dimension = d(2, 1, -3, 0);
    /// Electric charge, C = A·s.
    pub const CHARGE: Dimension = d(0, 0, 1, 1);
    /// Voltage, V = kg·m²/(s³·A).
    pub const VOLTAGE: Dimension = d(2, 1, -3, -1);
    /// Electric resistance, Ω = kg·m²/(s³·A²).
    pub const RESISTANCE: Dimension = d(2, 1, -3, -2);
    /// Capacitance, F = s⁴·A²/(kg·m²).
    pub const CAPACITANCE: Dimension = d(-2, -1, 4, 2);
    /// Inductance, H = kg·m²/(s²·A²).
    pub const INDUCTANCE: Dimension = d(2, 1, -2, -2);
    /// Magnetic flux, Wb = kg·m²/(s²·A).
    pub const MAGNETIC_FLUX: Dimension = d(2, 1, -2, -1);
    /// Magnetic field strength H (e.g. coercivity), A/m. Oersted converts to this.
    pub const MAGNETIC_FIELD: Dimension = d(-1, 0, 0, 1);
    /// Magnetic flux density B, T = kg/(s²·A).
    pub const FLUX_DENSITY: Dimension = d(0, 1, -2, -1);
    /// Frequency, Hz = 1/s.
    pub const FREQUENCY: Dimension = d(0, 0, -1, 0);
    /// Spatial frequency (wavenumber), 1/m.
    pub const SPATIAL_FREQUENCY: Dimension = d(-1, 0, 0, 0);
    /// Road roughness coefficient G_q(n0) of ISO 8608, m³ (= m²/(1/m)).
    pub const ROUGHNESS: Dimension = d(3, 0, 0, 0);
    /// White-noise power spectral density of a displacement, m²·s (= m²/Hz).
    pub const WHITE_NOISE_POWER: Dimension = d(2, 0, 1, 0);

    /// Product of two dimensions (exponents add).
    ///
    /// # Panics
    /// If an exponent overflows `i8`; see [`checked_mul`](Dimension::checked_mul).
    #[allow(clippy::should_implement_trait)] // `const fn` version; the trait is implemented too
    pub const fn mul(self, o: Dimension) -> Dimension {
        match self.checked_mul(o) {
            Some(d) => d,
            None => panic!("dimension exponent overflow in Dimension::mul"),
        }
    }

    /// Quotient of two dimensions (exponents subtract).
    ///
    /// # Panics
    /// If an exponent overflows `i8`; see [`checked_div`](Dimension::checked_div).
    #[allow(clippy::should_implement_trait)] // `const fn` version; the trait is implemented too
    pub const fn div(self, o: Dimension) -> Dimension {
        match self.checked_div(o) {
            Some(d) => d,
            None => panic!("dimension exponent overflow in Dimension::div"),
        }
    }

    /// Integer power of a dimension (exponents are multiplied by `n`).
    ///
    /// # Panics
    /// If an exponent overflows `i8`; see [`checked_powi`](Dimension::checked_powi).
    pub const fn powi(self, n: i8) -> Dimension {
        match self.checked_powi(n) {
            Some(d) => d,
            None => panic!("dimension exponent overflow in Dimension::powi"),
        }
    }

    /// Like [`mul`](Dimension::mul), but `None` on exponent overflow.
    pub const fn checked_mul(self, o: Dimension) -> Option<Dimension> {
        let mut out = [0i8; 7];
        let mut i = 0;
        while i < 7 {
            out[i] = match self.0[i].checked_add(o.0[i]) {
                Some(e) => e,
                None => return None,
            };
            i += 1;
        }
        Some(Dimension(out))
    }

    /// Like [`div`](Dimension::div), but `None` on exponent overflow.
    pub const fn checked_div(self, o: Dimension) -> Option<Dimension> {
        let mut out = [0i8; 7];
        let mut i = 0;
        while i < 7 {
            out[i] = match self.0[i].checked_sub(o.0[i]) {
                Some(e) => e,
                None => return None,
            };
            i += 1;
        }
        Some(Dimension(out))
    }

    /// Like [`powi`](Dimension::powi), but `None` on exponent overflow.
    pub const fn checked_powi(self, n: i8) -> Option<Dimension> {
        let mut out = [0i8; 7];
        let mut i = 0;
        while i < 7 {
            out[i] = match self.0[i].checked_mul(n) {
                Some(e) => e,
                None => return None,
            };
            i += 1;
        }
        Some(Dimension(out))
    }

    /// The reciprocal dimension, `NONE / self`.
    ///
    /// # Panics
    /// If an exponent is `i8::MIN`.
    pub const fn recip(self) -> Dimension {
        Dimension::NONE.div(self)
    }

    /// `true` if all exponents are zero.
    pub const fn is_dimensionless(self) -> bool {
        let mut i = 0;
        while i < 7 {
            if self.0[i] != 0 {
                return false;
            }
            i += 1;
        }
        true
    }

    /// A human-readable name for the common dimensions defined as constants
    /// (e.g. `"force"`, `"stiffness"`, `"magnetic field strength"`), or `None`.
    ///
    /// Where several constants share a dimension the more general name is
    /// used: [`ROUGHNESS`](Dimension::ROUGHNESS) is `"volume"` and
    /// [`ENERGY`](Dimension::ENERGY) covers torque.
    pub fn name(self) -> Option<&'static str> {
        const NAMES: &[(Dimension, &str)] = &[
            (Dimension::NONE, "dimensionless"),
            (Dimension::LENGTH, "length"),
            (Dimension::MASS, "mass"),
            (Dimension::TIME, "time"),
            (Dimension::CURRENT, "electric current"),
            (Dimension::TEMPERATURE, "temperature"),
            (Dimension::AMOUNT, "amount of substance"),
            (Dimension::LUMINOUS_INTENSITY, "luminous intensity"),
            (Dimension::AREA, "area"),
            (Dimension::VOLUME, "volume"),
            (Dimension::VELOCITY, "velocity"),
            (Dimension::ACCELERATION, "acceleration"),
            (Dimension::FORCE, "force"),
            (Dimension::STIFFNESS, "stiffness"),
            (Dimension::DAMPING, "damping coefficient"),
            (
                Dimension::QUADRATIC_DAMPING,
                "quadratic damping coefficient",
            ),
            (Dimension::DENSITY, "density"),
            (Dimension::PRESSURE, "pressure"),
            (Dimension::ENERGY, "energy"),
            (Dimension::POWER, "power"),
            (Dimension::CHARGE, "electric charge"),
            (Dimension::VOLTAGE, "voltage"),
            (Dimension::RESISTANCE, "resistance"),
            (Dimension::CAPACITANCE, "capacitance"),
            (Dimension::INDUCTANCE, "inductance"),
            (Dimension::MAGNETIC_FLUX, "magnetic flux"),
            (Dimension::MAGNETIC_FIELD, "magnetic field strength"),
            (Dimension::FLUX_DENSITY, "magnetic flux density"),
            (Dimension::FREQUENCY, "frequency"),
            (Dimension::SPATIAL_FREQUENCY, "spatial frequency"),
            (
                Dimension::WHITE_NOISE_POWER,
                "white-noise power spectral density",
            ),
        ];
        NAMES.iter().find(|(d, _)| *d == self).map(|(_, n)| *n)
    }

    /// Description for messages: `"force (kg*m/s^2)"`, or just the units if
    /// the dimension has no [`name`](Dimension::name).
    pub fn describe(self) -> String {
        match self.name() {
            Some(n) => format!("{n} ({self})"),
            None => self.to_string(),
        }
    }
}

impl std::ops::Mul for Dimension {
    type Output = Dimension;
    fn mul(self, o: Dimension) -> Dimension {
        Dimension::mul(self, o)
    }
}

impl std::ops::Div for Dimension {
    type Output = Dimension;
    fn div(self, o: Dimension) -> Dimension {
        Dimension::div(self, o)
    }
}

/// Writes `sym` or `sym^e` (e > 0).
fn write_power(f: &mut fmt::Formatter<'_>, sym: &str, e: i8) -> fmt::Result {
    if e == 1 {
        f.write_str(sym)
    } else {
        write!(f, "{sym}^{e}")
    }
}

impl fmt::Display for Dimension {
    /// SI base-unit form: `kg*m/s^2`, `1/s`, `kg*m^2/(s^3*A)`, `1` when dimensionless.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let num: Vec<usize> = DISPLAY_ORDER
            .into_iter()
            .filter(|&i| self.0[i] > 0)
            .collect();
        let den: Vec<usize> = DISPLAY_ORDER
            .into_iter()
            .filter(|&i| self.0[i] < 0)
            .collect();
        if num.is_empty() {
            f.write_str("1")?;
        }
        for (k, &i) in num.iter().enumerate() {
            if k > 0 {
                f.write_str("*")?;
            }
            write_power(f, SYMBOLS[i], self.0[i])?;
        }
        if den.is_empty() {
            return Ok(());
        }
        f.write_str("/")?;
        if den.len() > 1 {
            f.write_str("(")?;
        }
        for (k, &i) in den.iter().enumerate() {
            if k > 0 {
                f.write_str("*")?;
            }
            // `unsigned_abs` avoids overflow for i8::MIN.
            let e = self.0[i].unsigned_abs();
            if e == 1 {
                f.write_str(SYMBOLS[i])?;
            } else {
                write!(f, "{}^{e}", SYMBOLS[i])?;
            }
        }
        if den.len() > 1 {
            f.write_str(")")?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn display() {
        assert_eq!(Dimension::NONE.to_string(), "1");
        assert_eq!(Dimension::FORCE.to_string(), "kg*m/s^2");
        assert_eq!(Dimension::LENGTH.to_string(), "m");
        assert_eq!(Dimension::FREQUENCY.to_string(), "1/s");
        assert_eq!(Dimension::STIFFNESS.to_string(), "kg/s^2");
        assert_eq!(Dimension::VOLTAGE.to_string(), "kg*m^2/(s^3*A)");
        assert_eq!(Dimension::WHITE_NOISE_POWER.to_string(), "m^2*s");
        assert_eq!(Dimension::MAGNETIC_FIELD.to_string(), "A/m");
        assert_eq!(Dimension::CAPACITANCE.to_string(), "s^4*A^2/(kg*m^2)");
        assert_eq!(Dimension([0, 0, 0, 0, 1, -1, 0]).to_string(), "K/mol");
        assert_eq!(Dimension([-128, 0, 0, 0, 0, 0, 0]).to_string(), "1/m^128");
    }

    #[test]
    fn algebra() {
        assert_eq!(
            Dimension::FORCE.div(Dimension::LENGTH),
            Dimension::STIFFNESS
        );
        assert_eq!(
            Dimension::FORCE.mul(Dimension::TIME).div(Dimension::LENGTH),
            Dimension::DAMPING
        );
        assert_eq!(
            Dimension::FORCE
                .mul(Dimension::TIME.powi(2))
                .div(Dimension::AREA),
            Dimension::QUADRATIC_DAMPING
        );
        assert_eq!(Dimension::MASS / Dimension::VOLUME, Dimension::DENSITY);
        assert_eq!(Dimension::POWER / Dimension::CURRENT, Dimension::VOLTAGE);
        assert_eq!(
            Dimension::VOLTAGE / Dimension::CURRENT,
            Dimension::RESISTANCE
        );
        assert_eq!(
            Dimension::VOLTAGE * Dimension::TIME / Dimension::CURRENT,
            Dimension::INDUCTANCE
        );
        assert_eq!(
            Dimension::VOLTAGE * Dimension::TIME / Dimension::AREA,
            Dimension::FLUX_DENSITY
        );
        assert_eq!(
            Dimension::AREA / Dimension::SPATIAL_FREQUENCY,
            Dimension::ROUGHNESS
        );
        assert_eq!(
            Dimension::AREA / Dimension::FREQUENCY,
            Dimension::WHITE_NOISE_POWER
        );
        assert_eq!(Dimension::FREQUENCY.recip(), Dimension::TIME);
        assert!(Dimension::NONE.is_dimensionless());
        assert!(!Dimension::AREA.is_dimensionless());
        assert_eq!(Dimension([100, 0, 0, 0, 0, 0, 0]).checked_powi(2), None);
        assert_eq!(
            Dimension::LENGTH.powi(-3),
            Dimension::DENSITY.div(Dimension::MASS)
        );
    }

    #[test]
    fn names() {
        assert_eq!(Dimension::FORCE.name(), Some("force"));
        assert_eq!(Dimension::FORCE.describe(), "force (kg*m/s^2)");
        assert_eq!(Dimension([0, 0, 0, 0, 2, 0, 0]).name(), None);
    }
}
