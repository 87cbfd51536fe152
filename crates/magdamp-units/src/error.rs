//! Errors from parsing quantities and units.

use crate::Dimension;

/// Why a quantity or unit string could not be used.
///
/// Every variant carries the complete offending input as `text` so that the
/// message stands on its own, e.g. `unknown unit "furlong" in "3 furlong"`.
/// Callers usually add the TOML key or file position around it.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
pub enum UnitError {
    /// The input was empty or only whitespace.
    #[error("empty quantity \"{text}\": expected a number with an optional unit, e.g. \"9 N/mm\"")]
    Empty {
        /// The offending input.
        text: String,
    },

    /// The input does not start with a valid number.
    #[error(
        "invalid number in \"{text}\": expected a number such as \"9\", \"-8.8\", \".5\" \
         or \"1e-7\", optionally followed by a unit"
    )]
    BadNumber {
        /// The offending input.
        text: String,
    },

    /// The number is infinite or NaN, or the value overflows when converted to SI.
    #[error("non-finite value in \"{text}\": infinity, NaN and values too large for a 64-bit float are not allowed")]
    NonFinite {
        /// The offending input.
        text: String,
    },

    /// A unit symbol is not known (neither a unit nor a prefixed unit).
    #[error("unknown unit \"{unit}\" in \"{text}\"{}", hint(suggestion))]
    UnknownUnit {
        /// The unknown symbol, e.g. `"furlong"`.
        unit: String,
        /// The offending input.
        text: String,
        /// A likely intended spelling, e.g. `"Hz"` for `"hz"` or `"N*m"` for `"Nm"`.
        suggestion: Option<String>,
    },

    /// The unit expression is malformed.
    #[error("invalid unit syntax in \"{text}\" at character {}: {reason}", .position + 1)]
    Syntax {
        /// The offending input.
        text: String,
        /// 0-based offset of the problem in `text`, counted in characters
        /// (Unicode scalar values), not bytes. The message shows it 1-based.
        position: usize,
        /// What is wrong, e.g. `expected an integer exponent after '^'`.
        reason: String,
    },

    /// The quantity parsed but has the wrong dimension
    /// (from [`parse_quantity_as`](crate::parse_quantity_as) and
    /// [`Quantity::value_in`](crate::Quantity::value_in)).
    #[error("\"{text}\" has dimension {}, expected {}", found.describe(), expected.describe())]
    DimensionMismatch {
        /// The offending input.
        text: String,
        /// The dimension that was required.
        expected: Dimension,
        /// The dimension of `text`.
        found: Dimension,
    },
}

fn hint(suggestion: &Option<String>) -> String {
    match suggestion {
        Some(s) => format!(" (did you mean \"{s}\"?)"),
        None => String::new(),
    }
}

impl UnitError {
    /// The complete input the error refers to.
    pub fn text(&self) -> &str {
        match self {
            UnitError::Empty { text }
            | UnitError::BadNumber { text }
            | UnitError::NonFinite { text }
            | UnitError::UnknownUnit { text, .. }
            | UnitError::Syntax { text, .. }
            | UnitError::DimensionMismatch { text, .. } => text,
        }
    }
}
