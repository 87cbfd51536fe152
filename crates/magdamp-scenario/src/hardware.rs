//! The geometry forms of `[coil]` and `[magnet]`: a coil given by its winding (`[coil.winding]`)
//! and a permanent magnet given by its grade and diameter (`magnet.grade`, `magnet.diameter`).
//! Both resolve, through `magdamp_core::hardware`, to the same SI values the explicit form gives
//! (`magnet.turns`, `coil.resistance`, `coil.inductance`, `magnet.coercivity`, …).

use crate::error::{Result, ScenarioError};
use crate::reader::{type_name, Section};
use magdamp_core::hardware::coil::{DEFAULT_HEAT_TRANSFER, REFERENCE_TEMPERATURE};
use magdamp_core::hardware::{
    CoilDesign, CoilProperties, InsulationGrade, MagnetGrade, Packing, PermanentMagnet,
    ThermalModel, WindingWindow, Wire,
};
use magdamp_core::{Coil, MagnetCircuit, Scenario};
use magdamp_units::Dimension as D;
use toml::{Table, Value};

/// W/(m²·K).
const HEAT_TRANSFER: D = D([0, 1, -3, 0, -1, 0, 0]);

/// A `[coil.winding]` as read.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WindingSpec {
    /// Window, wire and packing.
    pub design: CoilDesign,
    /// Winding temperature at which the model's resistance is taken, K (default 20 °C).
    pub temperature: f64,
    /// How the coil sheds heat (for the temperature rise `magdamp show` reports).
    pub thermal: ThermalModel,
}

/// The permanent-magnet keys of the geometry form, as read.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(crate) struct MagnetForm {
    /// `magnet.grade`: gives the coercivity and the recoil permeability.
    pub grade: Option<&'static MagnetGrade>,
    /// `magnet.diameter`, m: gives the pole area.
    pub diameter: Option<f64>,
}

fn both(s: &Section, geometry: &str, explicit: &str) -> ScenarioError {
    ScenarioError::BadValue {
        key: s.key(explicit),
        reason: format!("give {} or {}, not both", s.key(explicit), s.key(geometry)),
    }
}

/// Reads `magnet.grade` and `magnet.diameter`; either given together with the key it replaces
/// (`coercivity` or `relative_permeability`; `pole_area`) is an error.
pub(crate) fn magnet_form(s: &Section) -> Result<MagnetForm> {
    let grade = match s.string("grade")? {
        None => None,
        Some(name) => Some(MagnetGrade::by_name(name, "magnet.grade")?),
    };
    if grade.is_some() {
        for key in ["coercivity", "relative_permeability"] {
            if s.has(key) {
                return Err(both(s, "grade", key));
            }
        }
    }
    let diameter = s.quantity("diameter", D::LENGTH)?;
    if diameter.is_some() && s.has("pole_area") {
        return Err(both(s, "diameter", "pole_area"));
    }
    if let Some(d) = diameter {
        if d <= 0.0 {
            return Err(ScenarioError::BadValue {
                key: s.key("diameter"),
                reason: "must be positive".into(),
            });
        }
    }
    Ok(MagnetForm { grade, diameter })
}

/// A temperature: `"60 °C"` / `"60 degC"`, or a quantity in K (`"333.15 K"`, a bare number).
fn temperature(s: &Section, key: &str, default: f64) -> Result<f64> {
    let t = match s.raw(key) {
        None => return Ok(default),
        Some(Value::String(text)) => {
            let trimmed = text.trim();
            let celsius = ["°C", "degC", "℃"]
                .iter()
                .find_map(|u| trimmed.strip_suffix(u));
            match celsius {
                Some(number) => {
                    let c: f64 = number.trim().parse().map_err(|_| ScenarioError::BadValue {
                        key: s.key(key),
                        reason: format!("\"{text}\" is not a temperature (write e.g. \"60 °C\")"),
                    })?;
                    c + 273.15
                }
                None => s.required(key, D::TEMPERATURE)?,
            }
        }
        Some(_) => s.required(key, D::TEMPERATURE)?,
    };
    if !(150.0..=700.0).contains(&t) {
        return Err(ScenarioError::BadValue {
            key: s.key(key),
            reason: format!(
                "{t} K ({:.1} °C) is not a winding temperature (write e.g. \"20 °C\"; a bare number is in K)",
                t - 273.15
            ),
        });
    }
    Ok(t)
}

fn insulation(s: &Section) -> Result<InsulationGrade> {
    let bad = |found: String| ScenarioError::BadValue {
        key: s.key("grade"),
        reason: format!("{found} is not an enamel grade: 1 or 2 (\"single\" or \"heavy\" build)"),
    };
    match s.raw("grade") {
        None => Ok(InsulationGrade::Grade1),
        Some(Value::Integer(n)) => {
            InsulationGrade::from_number(*n).ok_or_else(|| bad(n.to_string()))
        }
        Some(Value::String(t)) => match t.trim().to_ascii_lowercase().as_str() {
            "1" | "single" | "grade 1" => Ok(InsulationGrade::Grade1),
            "2" | "heavy" | "grade 2" => Ok(InsulationGrade::Grade2),
            _ => Err(bad(format!("\"{t}\""))),
        },
        Some(v) => Err(ScenarioError::WrongType {
            key: s.key("grade"),
            expected: "1 or 2".into(),
            found: type_name(v).into(),
        }),
    }
}

/// Reads `[coil.winding]` from the `[coil]` section, if it is there.
pub(crate) fn winding(coil: &Section) -> Result<Option<WindingSpec>> {
    if !coil.has("winding") {
        return Ok(None);
    }
    let w = coil.section("winding")?;
    let wire_name = w
        .string("wire")?
        .ok_or_else(|| w.missing("wire", " (e.g. \"0.30 mm\" or \"AWG 28\")"))?;
    let wire = Wire::parse(wire_name, insulation(&w)?, "coil.winding.wire")?;
    let packing = match (w.string("packing")?, w.number("fill_factor")?) {
        (Some(_), Some(_)) => {
            return Err(ScenarioError::BadValue {
                key: w.key("fill_factor"),
                reason: "give coil.winding.packing or coil.winding.fill_factor, not both".into(),
            })
        }
        (None, Some(k)) => Packing::FillFactor(k),
        (Some("orthocyclic") | None, None) => Packing::Orthocyclic,
        (Some("layered"), None) => Packing::Layered,
        (Some(other), None) => {
            return Err(ScenarioError::BadValue {
                key: w.key("packing"),
                reason: format!("\"{other}\" is not one of \"orthocyclic\", \"layered\" (or give coil.winding.fill_factor)"),
            })
        }
    };
    let spec = WindingSpec {
        design: CoilDesign {
            window: WindingWindow {
                inner_diameter: w.required("inner_diameter", D::LENGTH)?,
                outer_diameter: w.required("outer_diameter", D::LENGTH)?,
                length: w.required("length", D::LENGTH)?,
            },
            wire,
            packing,
        },
        temperature: temperature(&w, "temperature", REFERENCE_TEMPERATURE)?,
        thermal: ThermalModel {
            heat_transfer_coefficient: w.or(
                "heat_transfer_coefficient",
                HEAT_TRANSFER,
                DEFAULT_HEAT_TRANSFER,
            )?,
            ambient_temperature: temperature(&w, "ambient_temperature", REFERENCE_TEMPERATURE)?,
            surface_area: w.quantity("cooling_surface", D::AREA)?,
        },
    };
    if spec.thermal.heat_transfer_coefficient <= 0.0 {
        return Err(ScenarioError::BadValue {
            key: w.key("heat_transfer_coefficient"),
            reason: "must be positive".into(),
        });
    }
    if spec.thermal.surface_area.is_some_and(|a| a <= 0.0) {
        return Err(ScenarioError::BadValue {
            key: w.key("cooling_surface"),
            reason: "must be positive".into(),
        });
    }
    w.finish("")?;
    spec.design.validate()?;
    Ok(Some(spec))
}

/// The coil of a `[coil.winding]`: sets `magnet.turns` and returns the resistance at the
/// winding temperature and the inductance at the static gap. `coil.resistance` or
/// `coil.inductance` given as well is an error.
pub(crate) fn wound_coil(
    coil: &Section,
    spec: &WindingSpec,
    magnet: &mut MagnetCircuit,
) -> Result<Coil> {
    for key in ["resistance", "inductance"] {
        if coil.has(key) {
            return Err(both(coil, "winding", key));
        }
    }
    let props = spec.design.resolve(magnet)?;
    props.apply_to(magnet);
    coil.finish("")?;
    Ok(props.coil_at(spec.temperature))
}

/// Applied before a scenario is laid over its preset: a geometry form in `top` drops the
/// explicit keys it replaces from `base`, and the other way round, so that `preset = "bench"`
/// with `[coil.winding]` is not read as both forms at once.
pub(crate) fn drop_replaced(base: &mut Table, top: &Table) {
    let sub = |t: &Table, s: &str| t.get(s).and_then(Value::as_table).cloned();
    let (top_coil, top_magnet) = (sub(top, "coil"), sub(top, "magnet"));
    let has = |t: &Option<Table>, k: &str| t.as_ref().is_some_and(|t| t.contains_key(k));
    let mut drop = |section: &str, keys: &[&str]| {
        if let Some(Value::Table(t)) = base.get_mut(section) {
            for k in keys {
                t.remove(*k);
            }
        }
    };
    if has(&top_coil, "winding") {
        drop("coil", &["resistance", "inductance"]);
        drop("magnet", &["turns"]);
    }
    if has(&top_coil, "resistance") || has(&top_coil, "inductance") || has(&top_magnet, "turns") {
        drop("coil", &["winding"]);
    }
    if has(&top_magnet, "grade") {
        drop("magnet", &["coercivity", "relative_permeability"]);
    }
    if has(&top_magnet, "coercivity") || has(&top_magnet, "relative_permeability") {
        drop("magnet", &["grade"]);
    }
    if has(&top_magnet, "diameter") {
        drop("magnet", &["pole_area"]);
    }
    if has(&top_magnet, "pole_area") {
        drop("magnet", &["diameter"]);
    }
}

/// What the geometry forms of a scenario resolve to.
#[derive(Clone, Debug, PartialEq)]
pub struct ResolvedHardware {
    /// The `[coil.winding]` and the coil it gives, if the scenario has one.
    pub coil: Option<(WindingSpec, CoilProperties)>,
    /// The permanent magnet, if the scenario gives `magnet.grade` and `magnet.diameter`.
    pub magnet: Option<PermanentMagnet>,
    /// `magnet.grade`, also when given alone (with `magnet.pole_area`).
    pub grade: Option<&'static MagnetGrade>,
    /// `magnet.diameter`, m, also when given alone (with `magnet.coercivity`).
    pub diameter: Option<f64>,
}

impl ResolvedHardware {
    /// Whether the scenario uses a geometry form at all.
    pub fn is_empty(&self) -> bool {
        self.coil.is_none() && self.grade.is_none() && self.diameter.is_none()
    }
}

/// Reads the geometry forms of the merged scenario `table` again and resolves them against the
/// circuit of the scenario it gave (`scenario` is `table` read by the scenario reader).
pub(crate) fn resolve(table: &Table, scenario: &Scenario) -> Result<ResolvedHardware> {
    let root = Section::new("", table);
    let coil_section = root.section("coil")?;
    let magnet_section = root.section("magnet")?;
    let form = magnet_form(&magnet_section)?;
    let circuit = &scenario.quarter_car.magnet;
    let coil = match winding(&coil_section)? {
        Some(spec) => Some((spec, spec.design.resolve(circuit)?)),
        None => None,
    };
    let magnet = match (form.grade, form.diameter) {
        (Some(g), Some(d)) => Some(PermanentMagnet {
            grade: *g,
            diameter: d,
            thickness: circuit.thickness,
        }),
        _ => None,
    };
    Ok(ResolvedHardware {
        coil,
        magnet,
        grade: form.grade,
        diameter: form.diameter,
    })
}

fn celsius(k: f64) -> f64 {
    k - 273.15
}

/// The resolved values as TOML comments, for `magdamp show`: what the model takes, and the
/// coil's steady state at the driver's largest voltage.
pub fn comment_block(hw: &ResolvedHardware, scenario: &Scenario) -> String {
    let mut out = String::new();
    let mut line = |s: String| {
        out.push_str("# ");
        out.push_str(&s);
        out.push('\n');
    };
    let qc = &scenario.quarter_car;
    line("Resolved from the geometry above (the values the model runs with):".into());
    if let Some(g) = hw.grade {
        line(format!(
            "  magnet.grade = \"{}\": coercivity = \"{:.1} kA/m\" (−H_cB, minimum), relative_permeability = {}, B_r {:.2}–{:.2} T",
            g.name,
            g.model_coercivity() / 1e3,
            g.relative_permeability,
            g.remanence_min,
            g.remanence_max
        ));
    }
    match (hw.magnet, hw.diameter) {
        (Some(m), _) => line(format!(
            "  magnet Φ{:.1} mm × {:.2} mm: pole_area = \"{:.4} cm^2\", H_c d_m = {:.0} A",
            m.diameter * 1e3,
            m.thickness * 1e3,
            m.pole_area() * 1e4,
            -m.mmf()
        )),
        (None, Some(d)) => line(format!(
            "  magnet Φ{:.1} mm: pole_area = \"{:.4} cm^2\"",
            d * 1e3,
            qc.magnet.pole_area * 1e4
        )),
        (None, None) => {}
    }
    if let Some((spec, c)) = &hw.coil {
        let w = &spec.design.window;
        let layout = match spec.design.packing {
            Packing::FillFactor(k) => format!("copper fill factor {k}"),
            Packing::Orthocyclic => format!(
                "orthocyclic, {} layers of {} turns",
                c.layers, c.turns_per_layer
            ),
            Packing::Layered => {
                format!(
                    "layered, {} layers of {} turns",
                    c.layers, c.turns_per_layer
                )
            }
        };
        line(format!(
            "  winding Φ{:.2}/Φ{:.2} × {:.2} mm, {} ({:.3} mm over the enamel), {layout}",
            w.inner_diameter * 1e3,
            w.outer_diameter * 1e3,
            w.length * 1e3,
            spec.design.wire.describe(),
            spec.design.wire.overall_diameter() * 1e3
        ));
        line(format!("  magnet.turns = {}", c.turns));
        let u = qc.driver.max_voltage;
        let hot = c.at_voltage(u, &spec.thermal);
        let at_20 = if (spec.temperature - REFERENCE_TEMPERATURE).abs() > 1e-9 {
            format!(", {:.3} ohm at 20 °C", c.resistance_20c)
        } else {
            String::new()
        };
        line(format!(
            "  coil.resistance = \"{:.3} ohm\" at the winding temperature {:.1} °C ({:.3} ohm at the {:.1} °C steady state at {u} V{at_20})",
            c.resistance_at(spec.temperature),
            celsius(spec.temperature),
            hot.resistance,
            celsius(hot.temperature),
        ));
        line(format!(
            "  coil.inductance = \"{:.4} H\" (μ0 N² S / x_e at the {:.2} mm static gap)",
            c.inductance,
            qc.magnet.static_gap * 1e3
        ));
        line(format!(
            "  mean turn {:.2} mm, wire {:.2} m, copper {:.1} g, copper fill {:.3}",
            c.mean_turn_length * 1e3,
            c.wire_length,
            c.copper_mass * 1e3,
            c.copper_fill
        ));
        line(format!(
            "  at driver.max_voltage = {u} V: cold {:.3} A, {:.2} W, {:.2} A/mm²; steady {:.3} A, {:.2} W, \
             {:.1} °C ({:.1} K over {:.1} °C ambient; {:.1} cm² at {} W/(m²·K))",
            u / c.resistance_20c,
            u * u / c.resistance_20c,
            u / c.resistance_20c / spec.design.wire.copper_area() * 1e-6,
            hot.current,
            hot.power,
            celsius(hot.temperature),
            hot.temperature_rise,
            celsius(spec.thermal.ambient_temperature),
            c.cooling_surface(&spec.thermal) * 1e4,
            spec.thermal.heat_transfer_coefficient
        ));
        // What the coil can do to the pull at rest: the force at the static gap with no
        // current and with the steady current at the largest voltage, either way (the driver's
        // current limit applies too). Positive current weakens the pull.
        let i = hot.current.min(qc.driver.max_current);
        let z = qc.magnet.static_gap;
        let (weak, rest, strong) = (
            qc.magnet.force(z, i),
            qc.magnet.force(z, 0.0),
            qc.magnet.force(z, -i),
        );
        line(format!(
            "  pull at the {:.2} mm static gap: {rest:.1} N at 0 A, {weak:.1} N at +{i:.3} A, \
             {strong:.1} N at −{i:.3} A: the coil moves it by {:.1} N",
            z * 1e3,
            strong - weak
        ));
    }
    out
}
