//! The laser displacement sensor: a linear 0–5 V analog output turned into body displacement.
//!
//! The sensor reports a distance `d = offset + scale · V` over its measuring range. Mounted above
//! the damper's top plate and looking down (`mount = "above"`, the paper's rig), the body moving
//! up shortens the distance, so the body displacement is `x = reference − d`; mounted below
//! (`"below"`), `x = d − reference`. `reference` is the distance at the static point (default:
//! the middle of the range).

/// Calibration of one laser.
#[derive(Clone, Debug, PartialEq)]
pub struct Laser {
    /// The model's name (`HG-C1030`, `HG-C1050` or `custom`).
    pub model: String,
    /// Distance per volt, m/V.
    pub scale: f64,
    /// Distance at 0 V, m.
    pub offset: f64,
    /// Distance at the static point (zero displacement), m.
    pub reference: f64,
    /// +1 when mounted below (distance grows with the body), −1 when above (the default).
    pub sign: f64,
    /// Lowest output voltage (the near end of the range), V.
    pub volts_min: f64,
    /// Highest output voltage (the far end of the range), V.
    pub volts_max: f64,
}

/// A named laser: scale, distance at 0 V, output range.
#[derive(Clone, Copy, Debug)]
pub struct LaserPreset {
    /// Model name.
    pub name: &'static str,
    /// Distance per volt, m/V.
    pub scale: f64,
    /// Distance at 0 V, m.
    pub offset: f64,
    /// Output range, V.
    pub volts: (f64, f64),
    /// One line on what it is.
    pub description: &'static str,
}

/// The named lasers. The paper prints HG-C1050, but its 30 ± 5 mm range and 10 µm are the
/// HG-C1030's.
pub const LASER_PRESETS: [LaserPreset; 2] = [
    LaserPreset {
        name: "HG-C1030",
        scale: 2e-3,
        offset: 25e-3,
        volts: (0.0, 5.0),
        description: "Panasonic HG-C1030: 30 ± 5 mm, 2 mm/V over 0-5 V (the paper's rig)",
    },
    LaserPreset {
        name: "HG-C1050",
        scale: 6e-3,
        offset: 35e-3,
        volts: (0.0, 5.0),
        description: "Panasonic HG-C1050: 50 ± 15 mm, 6 mm/V over 0-5 V",
    },
];

impl Laser {
    /// A named laser, mounted above, its reference at the middle of the range.
    pub fn preset(name: &str) -> Option<Laser> {
        LASER_PRESETS
            .iter()
            .find(|p| p.name == name)
            .map(|p| Laser {
                model: p.name.to_string(),
                scale: p.scale,
                offset: p.offset,
                reference: p.offset + p.scale * 0.5 * (p.volts.0 + p.volts.1),
                sign: -1.0,
                volts_min: p.volts.0,
                volts_max: p.volts.1,
            })
    }

    /// Body displacement for an output voltage, m.
    #[inline]
    pub fn displacement(&self, volts: f64) -> f64 {
        self.sign * (self.offset + self.scale * volts - self.reference)
    }

    /// The output voltage for a body displacement (the inverse of [`Laser::displacement`]), V,
    /// clamped to the output range as the real sensor's output is.
    #[inline]
    pub fn volts(&self, displacement: f64) -> f64 {
        let d = self.reference + self.sign * displacement;
        ((d - self.offset) / self.scale).clamp(self.volts_min, self.volts_max)
    }

    /// The displacement range the laser can see, `(min, max)`, m.
    pub fn displacement_range(&self) -> (f64, f64) {
        let a = self.displacement(self.volts_min);
        let b = self.displacement(self.volts_max);
        (a.min(b), a.max(b))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hg_c1030_maps_its_range() {
        let l = Laser::preset("HG-C1030").unwrap();
        // Above the body: 0 V = 25 mm (body 5 mm up), 5 V = 35 mm (5 mm down), 2.5 V = static point.
        assert!((l.displacement(0.0) - 5e-3).abs() < 1e-15);
        assert!((l.displacement(5.0) + 5e-3).abs() < 1e-15);
        assert!(l.displacement(2.5).abs() < 1e-15);
        assert!((l.volts(1e-3) - 2.0).abs() < 1e-12);
        assert_eq!(l.volts(1.0), 0.0); // clamped like the real output
    }

    #[test]
    fn hg_c1050_is_six_mm_per_volt() {
        let l = Laser::preset("HG-C1050").unwrap();
        assert!((l.reference - 50e-3).abs() < 1e-15);
        let (lo, hi) = l.displacement_range();
        assert!((lo + 15e-3).abs() < 1e-15 && (hi - 15e-3).abs() < 1e-15);
        assert!((l.displacement(2.0) - l.displacement(3.0) - 6e-3).abs() < 1e-15);
    }
}
