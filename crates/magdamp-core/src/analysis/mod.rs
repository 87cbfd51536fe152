//! Signal analysis: Welch PSD and ISO 2631-1 comfort weighting.

pub mod iso2631;
pub mod psd;

pub use iso2631::{wk, Comfort, WkFilter};
pub use psd::{welch, Psd, PsdError};
