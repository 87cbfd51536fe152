//! Signal analysis.

pub mod psd;

pub use psd::{welch, Psd, PsdError};
