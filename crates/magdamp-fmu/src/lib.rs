//! # magdamp-fmu
//!
//! An FMI 2.0 co-simulation FMU of the magdamp model, in two kinds:
//!
//! - **damper** — the component alone: body and wheel displacement and velocity and the driver
//!   command in; the force on the body, coil current, gap, magnet and damper forces out. The coil
//!   current is its one state.
//! - **quarter-car** — the whole plant: road displacement and the driver command in; the
//!   `timeseries.csv` quantities out.
//!
//! Both step the one core model (`magdamp_core::Plant::step` and `Plant::evaluate`); this crate
//! only adds the FMI state machine and the C API. The library builds as a `cdylib` (the FMU's
//! `binaries/<platform>/<modelIdentifier>.so`, exporting every `fmi2…` function) and as an `rlib`
//! for `magdamp fmu`, which writes `modelDescription.xml`, `resources/model.json` (the parameters'
//! start values, read by the binary at `fmi2Instantiate`) and `documentation/index.html` from the
//! same tables.
//!
//! ```
//! use magdamp_fmu::{FmuConfig, Instance, Kind};
//! let scenario = magdamp_scenario::load("paper").unwrap();
//! let config = FmuConfig::from_scenario(Kind::QuarterCar, &scenario);
//! let mut fmu = Instance::new(config).unwrap();
//! fmu.setup_experiment(0.0, None).unwrap();
//! fmu.enter_initialization().unwrap();
//! fmu.exit_initialization().unwrap();
//! let road = fmu.layout().real_vr("road_m").unwrap();
//! fmu.set_real(road, 0.01).unwrap(); // a 10 mm road step
//! for k in 0..100 {
//!     fmu.do_step(k as f64 * 1e-3, 1e-3).unwrap(); // 10 RK4 steps of 0.1 ms each
//! }
//! let body = fmu.layout().real_vr("body_disp_m").unwrap();
//! assert!(fmu.get_real(body).unwrap() > 0.0);
//! ```
#![warn(missing_docs)]

mod config;
mod description;
pub mod ffi;
mod instance;
pub mod variables;

pub use config::{FmuConfig, Layout, RealVariable, FORMAT};
pub use description::{documentation, model_description, model_name};
pub use instance::{Dynamic, Instance, Phase};
pub use variables::Kind;
