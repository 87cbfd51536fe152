//! Physical quantities with units, as written in magdamp scenario files.
//!
//! Scenario files give values as strings such as `"9 N/mm"`, `"-8.8 kOe"`,
//! `"10 N/(mm/s)"` or `"1e-7 m^2*s"`. [`parse_quantity`] converts such a
//! string to SI and returns the value together with its [`Dimension`], so the
//! caller can check it against what a key expects ([`parse_quantity_as`] does
//! both in one step).
//!
//! ```
//! use magdamp_units::{parse_quantity, parse_quantity_as, parse_unit, Dimension};
//!
//! let k = parse_quantity("9 N/mm").unwrap();
//! assert_eq!(k.value, 9000.0); // N/m
//! assert_eq!(k.dimension, Dimension::STIFFNESS);
//!
//! let c = parse_quantity_as("10 N/(mm/s)", Dimension::DAMPING).unwrap();
//! assert_eq!(c, 10_000.0); // N*s/m
//!
//! let hc = parse_quantity("-8.8 kOe").unwrap(); // 1 Oe = 1000/(4π) A/m
//! assert!((hc.value + 700_281.75).abs() < 0.01);
//! assert_eq!(hc.dimension, Dimension::MAGNETIC_FIELD);
//!
//! assert_eq!(parse_unit("mm").unwrap().value, 0.001);
//! assert_eq!(Dimension::FORCE.to_string(), "kg*m/s^2");
//!
//! let err = parse_quantity("3 furlong").unwrap_err();
//! assert_eq!(err.to_string(), r#"unknown unit "furlong" in "3 furlong""#);
//! ```
//!
//! # Syntax
//!
//! A quantity is a number in Rust `f64` syntax (`-8.8`, `1e-7`, `.5`, `+3`),
//! then optional whitespace, then an optional unit expression; a bare number
//! is dimensionless. `inf` and `nan` are rejected.
//!
//! ```text
//! expression = term (('*' | '·' | '/') term)*      left-associative: a/b*c = (a/b)*c
//! term       = factor ('^' integer)?               integer may be signed: s^-1, s^(-1)
//! factor     = unit | '(' expression ')' | '1'      so 1/s and 1/m work
//! ```
//!
//! Spaces are allowed around operators but never mean multiplication:
//! `"N m"` is an error suggesting `"N*m"`. Exponents apply to the prefixed
//! unit: `cm^2` is 1e-4 m².
//!
//! # Units
//!
//! Symbols are case-sensitive.
//!
//! | Symbol | Unit | SI value |
//! |---|---|---|
//! | `m`, `g`, `s`, `A`, `K`, `mol`, `cd` | base units (mass via gram: `kg` = k + g) | |
//! | `N`, `Pa`, `J`, `W`, `C`, `V`, `F`, `H`, `Wb`, `T`, `Hz` | derived SI units | |
//! | `ohm`, `Ω` (U+03A9), `Ω` (U+2126) | ohm | |
//! | `Oe` | oersted | 1000/(4π) A/m |
//! | `min` | minute (no prefixes) | 60 s |
//! | `h` | hour (no prefixes) | 3600 s |
//! | `L` | litre | 1e-3 m³ |
//! | `bar` | bar | 1e5 Pa |
//!
//! Every unit except `min` and `h` takes one SI prefix: `Y Z E P T G M k h da
//! d c m u µ μ n p f a z y` (`u`, `µ` U+00B5 and `μ` U+03BC are all micro).
//! An exact unit symbol wins over a prefixed reading, so `h` is the hour, `T`
//! the tesla, `Pa` the pascal and `cd` the candela; `kh` is not a unit.
//! Angles, temperatures in °C and the gauss are deliberately not supported.
//!
//! # Exactness
//!
//! Powers of ten from prefixes, grams and the number's own exponent are
//! combined exactly before the decimal number is converted to binary, so the
//! result is the correctly rounded SI value whenever the units are decimal
//! multiples of SI units: `"9 N/mm"` is exactly `9000.0`, `"0.1 ms"` is
//! exactly `1e-4`, `"2 cm^2"` is exactly `2e-4`. Other factors (60, 3600, 4π)
//! cost at most a few rounding steps.

#![warn(missing_docs)]

mod dimension;
mod error;
mod parse;
mod units;

pub use dimension::Dimension;
pub use error::UnitError;

use std::fmt;
use std::str::FromStr;

/// A value in SI units with its dimension.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Quantity {
    /// The value in coherent SI units (m, kg, s, A, ... and their products).
    pub value: f64,
    /// The dimension of the value.
    pub dimension: Dimension,
}

impl Quantity {
    /// A quantity from an SI value and its dimension.
    pub const fn new(value: f64, dimension: Dimension) -> Self {
        Quantity { value, dimension }
    }

    /// A dimensionless quantity.
    pub const fn dimensionless(value: f64) -> Self {
        Quantity {
            value,
            dimension: Dimension::NONE,
        }
    }

    /// The value expressed in `unit` (e.g. `"mm"`, `"kOe"`), if the
    /// dimensions agree: `Quantity::new(0.004, Dimension::LENGTH).value_in("mm")`
    /// is `4.0`.
    ///
    /// ```
    /// # use magdamp_units::parse_quantity;
    /// let v = parse_quantity("3.6 km/h").unwrap();
    /// assert_eq!(v.value, 1.0);
    /// assert!((v.value_in("km/h").unwrap() - 3.6).abs() < 1e-12);
    /// assert!(v.value_in("km").is_err());
    /// ```
    pub fn value_in(&self, unit: &str) -> Result<f64, UnitError> {
        let u = parse_unit(unit)?;
        if u.dimension != self.dimension {
            return Err(UnitError::DimensionMismatch {
                text: unit.into(),
                expected: self.dimension,
                found: u.dimension,
            });
        }
        Ok(self.value / u.value)
    }
}

impl fmt::Display for Quantity {
    /// `"9000 kg/s^2"`, or just the number when dimensionless. The output
    /// parses back with [`parse_quantity`]; precision options apply to the value.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fmt::Display::fmt(&self.value, f)?;
        if !self.dimension.is_dimensionless() {
            write!(f, " {}", self.dimension)?;
        }
        Ok(())
    }
}

impl FromStr for Quantity {
    type Err = UnitError;
    /// Same as [`parse_quantity`].
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        parse_quantity(s)
    }
}

/// Parses `"number [unit expression]"` and converts it to SI.
///
/// Leading and trailing whitespace is ignored; a bare number is dimensionless.
/// See the [crate documentation](crate) for the syntax and the units.
///
/// ```
/// # use magdamp_units::{parse_quantity, Dimension};
/// let q = parse_quantity("870 kg/m^3").unwrap();
/// assert_eq!((q.value, q.dimension), (870.0, Dimension::DENSITY));
/// assert_eq!(parse_quantity("0.5").unwrap().dimension, Dimension::NONE);
/// assert!(parse_quantity("9 N m").is_err()); // write "N*m"
/// ```
pub fn parse_quantity(text: &str) -> Result<Quantity, UnitError> {
    parse::quantity(text)
}

/// Parses a unit expression alone and returns its SI scale factor and
/// dimension: `"mm"` gives 0.001 m, `"N/(mm/s)"` gives 1000 kg/s.
///
/// ```
/// # use magdamp_units::{parse_unit, Dimension};
/// let u = parse_unit("cm^2").unwrap();
/// assert_eq!((u.value, u.dimension), (1e-4, Dimension::AREA));
/// assert_eq!(parse_unit("1/s").unwrap().dimension, Dimension::FREQUENCY);
/// ```
pub fn parse_unit(text: &str) -> Result<Quantity, UnitError> {
    parse::unit(text)
}

/// Parses a quantity and checks that it has the `expected` dimension,
/// returning the SI value.
///
/// ```
/// # use magdamp_units::{parse_quantity_as, Dimension};
/// assert_eq!(parse_quantity_as("4 mm", Dimension::LENGTH).unwrap(), 0.004);
/// let err = parse_quantity_as("9 N/mm", Dimension::FORCE).unwrap_err();
/// assert_eq!(
///     err.to_string(),
///     r#""9 N/mm" has dimension stiffness (kg/s^2), expected force (kg*m/s^2)"#
/// );
/// ```
pub fn parse_quantity_as(text: &str, expected: Dimension) -> Result<f64, UnitError> {
    let q = parse_quantity(text)?;
    if q.dimension != expected {
        return Err(UnitError::DimensionMismatch {
            text: text.into(),
            expected,
            found: q.dimension,
        });
    }
    Ok(q.value)
}
