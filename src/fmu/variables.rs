//! The generic vocabulary of an FMU's variable table: [`VarDef`] (name, value reference, type,
//! causality, variability, units, start/min/max, description, direct-feedthrough
//! dependencies), the unit and type definitions both FMUs declare, and [`VariableStore`], the
//! values of one instance's variables with the generic by-value-reference access and range
//! checks the models share.
//!
//! Value references are an interface: they are stable across versions (a change bumps
//! [`INTERFACE_VERSION`]). Reals use 0..99, Integers 100..199, Booleans 200..299.

use super::model::{ModelError, Phase};

/// Version of the variable interface (names, value references, types, units). 2: `scheduling`
/// became the Enumeration `Scheduling`, `mode_damping` got the unit "1" (issue 14). 3: the
/// `thrust` input of `HypersonicLPV` and the system models (issue 15).
pub const INTERFACE_VERSION: u32 = 3;

/// Value reference of `time`, the independent variable FMI 3.0 requires in every
/// modelDescription (FMI 3 value references are unique across all types; the tables use
/// 0..299). FMI 2 does not declare it. fmi3GetFloat64 returns the FMU's time for it; it cannot
/// be set.
pub const TIME_VR: u32 = 1000;

/// FMI base type of a variable.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum VarType {
    /// FMI Real (f64).
    Real,
    /// FMI Integer (i32).
    Integer,
    /// FMI Boolean.
    Boolean,
}

/// FMI causality.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Causality {
    /// Set before or during initialization, fixed afterwards.
    Parameter,
    /// Set by the host between steps.
    Input,
    /// Computed by the model.
    Output,
}

/// FMI variability.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Variability {
    /// Constant after initialization.
    Fixed,
    /// May change at any time.
    Continuous,
    /// Changes only at communication points.
    Discrete,
}

/// One scalar variable.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VarDef {
    /// Name (as in modelDescription.xml).
    pub name: &'static str,
    /// Value reference (unique per type).
    pub vr: u32,
    /// FMI type.
    pub ty: VarType,
    /// Causality.
    pub causality: Causality,
    /// Variability.
    pub variability: Variability,
    /// Declared type in TypeDefinitions (carries quantity, unit, display unit).
    pub declared_type: Option<&'static str>,
    /// Unit (must be one of [`UNITS`]).
    pub unit: Option<&'static str>,
    /// Start value (Boolean: 0/1); `None` for outputs (initial = calculated).
    pub start: Option<f64>,
    /// Smallest accepted value (None: unbounded).
    pub min: Option<f64>,
    /// Largest accepted value (None: unbounded).
    pub max: Option<f64>,
    /// Description shown by hosts.
    pub description: &'static str,
    /// For outputs: the inputs they depend on directly (direct feedthrough).
    pub depends_on: &'static [&'static str],
}

/// Constructor of a [`VarDef`] usable in `const` tables.
#[allow(clippy::too_many_arguments)]
pub const fn var(
    name: &'static str,
    vr: u32,
    ty: VarType,
    causality: Causality,
    variability: Variability,
    declared_type: Option<&'static str>,
    unit: Option<&'static str>,
    start: Option<f64>,
    min: Option<f64>,
    max: Option<f64>,
    description: &'static str,
    depends_on: &'static [&'static str],
) -> VarDef {
    VarDef {
        name,
        vr,
        ty,
        causality,
        variability,
        declared_type,
        unit,
        start,
        min,
        max,
        description,
        depends_on,
    }
}

/// A continuous Real output (initial = calculated, no start value).
pub const fn output(
    name: &'static str,
    vr: u32,
    declared_type: Option<&'static str>,
    unit: Option<&'static str>,
    description: &'static str,
    depends_on: &'static [&'static str],
) -> VarDef {
    var(
        name,
        vr,
        VarType::Real,
        Causality::Output,
        Variability::Continuous,
        declared_type,
        unit,
        None,
        None,
        None,
        description,
        depends_on,
    )
}

/// Look up a variable by value reference and type.
pub fn find(vars: &[VarDef], ty: VarType, vr: u32) -> Option<&VarDef> {
    vars.iter().find(|v| v.ty == ty && v.vr == vr)
}

/// Display units: display = factor * value.
pub const DEG_PER_RAD: f64 = 180.0 / std::f64::consts::PI;

/// Unit definitions: (name, SI base exponents as (symbol, exponent), factor, offset,
/// display unit (name, factor)). FMI: value_SI = factor * value + offset.
pub struct UnitDef {
    /// Name (as in modelDescription.xml).
    pub name: &'static str,
    /// SI base units with their exponents.
    pub base: &'static [(&'static str, i32)],
    /// value_SI = factor * value + offset.
    pub factor: f64,
    /// value_SI = factor * value + offset.
    pub offset: f64,
    /// Display unit and its factor (display = factor * value).
    pub display: Option<(&'static str, f64)>,
}

/// Offset of degF in K: 0 degF = 459.67 * 5/9 K (value_SI = 5/9 * value + offset), the
/// double nearest to the exact value; written in full (shortest round-trip) precision.
pub const DEG_F_OFFSET_K: f64 = 459.67 * 5.0 / 9.0;

/// The units of both FMUs (docs/fmu.md §3): degF as K with factor 5/9 and offset
/// [`DEG_F_OFFSET_K`], ft as m with factor 0.3048 (exact by definition), rad with a deg
/// display unit, Hz as s^-1, and "1" for dimensionless ratios (all exponents zero).
pub const UNITS: &[UnitDef] = &[
    UnitDef {
        name: "degF",
        base: &[("K", 1)],
        factor: 5.0 / 9.0,
        offset: DEG_F_OFFSET_K,
        display: None,
    },
    UnitDef {
        name: "ft",
        base: &[("m", 1)],
        factor: 0.3048,
        offset: 0.0,
        display: None,
    },
    UnitDef {
        name: "ft/s",
        base: &[("m", 1), ("s", -1)],
        factor: 0.3048,
        offset: 0.0,
        display: None,
    },
    UnitDef {
        name: "rad",
        base: &[("rad", 1)],
        factor: 1.0,
        offset: 0.0,
        display: Some(("deg", DEG_PER_RAD)),
    },
    UnitDef {
        name: "rad/s",
        base: &[("rad", 1), ("s", -1)],
        factor: 1.0,
        offset: 0.0,
        display: Some(("deg/s", DEG_PER_RAD)),
    },
    UnitDef {
        name: "Hz",
        base: &[("s", -1)],
        factor: 1.0,
        offset: 0.0,
        display: None,
    },
    UnitDef {
        name: "lbf/ft",
        base: &[("kg", 1), ("s", -2)],
        // 4.4482216152605 N / 0.3048 m
        factor: 14.593902937206364,
        offset: 0.0,
        display: None,
    },
    UnitDef {
        name: "W/m2",
        base: &[("kg", 1), ("s", -3)],
        factor: 1.0,
        offset: 0.0,
        display: None,
    },
    UnitDef {
        name: "J/(m2.K)",
        base: &[("kg", 1), ("s", -2), ("K", -1)],
        factor: 1.0,
        offset: 0.0,
        display: None,
    },
    UnitDef {
        name: "s",
        base: &[("s", 1)],
        factor: 1.0,
        offset: 0.0,
        display: None,
    },
    UnitDef {
        name: "1",
        base: &[],
        factor: 1.0,
        offset: 0.0,
        display: None,
    },
];

/// A Real type definition (SimpleType).
pub struct TypeDef {
    /// Name (as in modelDescription.xml).
    pub name: &'static str,
    /// Physical quantity.
    pub quantity: &'static str,
    /// Unit (one of [`UNITS`]).
    pub unit: Option<&'static str>,
    /// Default display unit.
    pub display_unit: Option<&'static str>,
    /// Smallest accepted value (None: unbounded).
    pub min: Option<f64>,
    /// Largest accepted value (None: unbounded).
    pub max: Option<f64>,
}

const fn real_type(
    name: &'static str,
    quantity: &'static str,
    unit: Option<&'static str>,
    display_unit: Option<&'static str>,
) -> TypeDef {
    TypeDef {
        name,
        quantity,
        unit,
        display_unit,
        min: None,
        max: None,
    }
}

/// Type definitions.
pub const TYPES: &[TypeDef] = &[
    real_type(
        "Temperature",
        "ThermodynamicTemperature",
        Some("degF"),
        None,
    ),
    real_type("Angle", "Angle", Some("rad"), Some("deg")),
    real_type(
        "AngularVelocity",
        "AngularVelocity",
        Some("rad/s"),
        Some("deg/s"),
    ),
    real_type("Velocity", "Velocity", Some("ft/s"), None),
    real_type("ThrustPerSpan", "ForcePerLength", Some("lbf/ft"), None),
    real_type("HeatFlux", "HeatFluxDensity", Some("W/m2"), None),
    real_type("ThermalMass", "HeatCapacityPerArea", Some("J/(m2.K)"), None),
    real_type("Time", "Time", Some("s"), None),
    real_type("EquivalenceRatio", "Dimensionless", Some("1"), None),
    real_type("Length", "Length", Some("ft"), None),
    real_type("Frequency", "Frequency", Some("Hz"), None),
    real_type("DampingRatio", "DampingRatio", Some("1"), None),
    TypeDef {
        name: "Uncertainty",
        quantity: "Dimensionless",
        unit: None,
        display_unit: None,
        min: Some(-1.0),
        max: Some(1.0),
    },
];

/// One item of an Enumeration type.
pub struct EnumItem {
    /// Name (as in modelDescription.xml).
    pub name: &'static str,
    /// Its integer value (what fmi2Get/SetInteger and fmi3Get/SetInt64 carry).
    pub value: i32,
    /// Description shown by hosts.
    pub description: &'static str,
}

/// An Enumeration type definition. A variable of the table is of this type when its type is
/// [`VarType::Integer`] and its `declared_type` names an entry of [`ENUM_TYPES`]; FMI 2
/// accesses it as Integer, FMI 3 as Int64.
pub struct EnumTypeDef {
    /// Name (as in modelDescription.xml).
    pub name: &'static str,
    /// The items, in value order.
    pub items: &'static [EnumItem],
}

/// The Enumeration types: `Scheduling`, which controller drives the loop (the codes of
/// [`crate::sim::Scheduling`]).
pub const ENUM_TYPES: &[EnumTypeDef] = &[EnumTypeDef {
    name: "Scheduling",
    items: &[
        EnumItem {
            name: "LPV",
            value: crate::sim::Scheduling::Lpv.code(),
            description: "K(T), scheduled on the temperature input",
        },
        EnumItem {
            name: "FrozenLow",
            value: crate::sim::Scheduling::FrozenLow.code(),
            description: "the controller frozen at the lower vertex T = 0 degF",
        },
        EnumItem {
            name: "FrozenHigh",
            value: crate::sim::Scheduling::FrozenHigh.code(),
            description: "the controller frozen at the upper vertex T = 5000 degF",
        },
    ],
}];

/// The Enumeration type a variable is declared with, if any.
pub fn enum_type(v: &VarDef) -> Option<&'static EnumTypeDef> {
    if v.ty != VarType::Integer {
        return None;
    }
    let name = v.declared_type?;
    ENUM_TYPES.iter().find(|t| t.name == name)
}

/// The values of one instance's variables, in table order (outputs hold 0 here: a model
/// computes them), with generic access by (type, value reference) and the range checks.
#[derive(Debug, Clone)]
pub struct VariableStore {
    vars: &'static [VarDef],
    values: Vec<f64>,
}

/// What a successful set call did.
#[derive(Debug, Default, Clone, PartialEq)]
pub struct SetReport {
    /// One message per value that was refused (out of range or non-finite) and not applied.
    pub discarded: Vec<String>,
    /// A parameter changed value (a model derived from the parameters must be rebuilt).
    pub parameters_changed: bool,
}

/// Why `v` cannot be set into `var`, in the words of the log (docs/fmu.md): not a finite
/// number, or the value and the bound it is outside of; `None` when it is accepted.
fn refusal(var: &VarDef, v: f64) -> Option<String> {
    if !v.is_finite() {
        return Some("not a finite number".to_string());
    }
    let range = || {
        format!(
            "[{}, {}]",
            var.min.map_or("-inf".into(), |m| m.to_string()),
            var.max.map_or("+inf".into(), |m| m.to_string())
        )
    };
    match (var.min, var.max) {
        (Some(m), _) if v < m => Some(format!("below the minimum {m}: outside {}", range())),
        (_, Some(m)) if v > m => Some(format!("above the maximum {m}: outside {}", range())),
        _ => None,
    }
}

impl VariableStore {
    /// The start values of `vars` (outputs 0).
    pub fn new(vars: &'static [VarDef]) -> Self {
        let mut s = VariableStore {
            vars,
            values: Vec::new(),
        };
        s.reset();
        s
    }

    /// Back to the start values.
    pub fn reset(&mut self) {
        self.values = self
            .vars
            .iter()
            .map(|v| {
                if v.causality == Causality::Output {
                    0.0
                } else {
                    v.start.unwrap_or(0.0)
                }
            })
            .collect();
    }

    /// The table.
    pub fn vars(&self) -> &'static [VarDef] {
        self.vars
    }

    /// All values, in table order.
    pub fn values(&self) -> &[f64] {
        &self.values
    }

    /// Position in the table of (type, value reference).
    pub fn index(&self, ty: VarType, vr: u32) -> Option<usize> {
        self.vars.iter().position(|v| v.ty == ty && v.vr == vr)
    }

    /// Position in the table of a variable the model itself declares (panics otherwise).
    pub fn index_of(&self, ty: VarType, vr: u32) -> usize {
        self.index(ty, vr)
            .expect("value reference of the model's own table")
    }

    /// Value at table position `k`.
    pub fn at(&self, k: usize) -> f64 {
        self.values[k]
    }

    /// Position of `vr` of type `ty`, refusing an unknown reference.
    pub fn index_checked(&self, ty: VarType, vr: u32) -> Result<usize, ModelError> {
        self.index(ty, vr)
            .ok_or_else(|| ModelError::Refused(format!("unknown {ty:?} value reference {vr}")))
    }

    /// Validate a get call's references (an unknown one is refused before anything is
    /// computed) and say whether any is an output, without allocating (a host reads every
    /// step).
    pub fn reads_output(&self, ty: VarType, vrs: &[u32]) -> Result<bool, ModelError> {
        let mut any = false;
        for vr in vrs {
            any |= self.vars[self.index_checked(ty, *vr)?].causality == Causality::Output;
        }
        Ok(any)
    }

    /// Positions of `vrs` of type `ty`, refusing an unknown reference.
    pub fn indices(&self, ty: VarType, vrs: &[u32]) -> Result<Vec<usize>, ModelError> {
        vrs.iter().map(|vr| self.index_checked(ty, *vr)).collect()
    }

    /// Set values (as f64; Integers and Booleans converted by the caller). The whole call is
    /// validated first (unknown reference, an output, a fixed parameter after initialization:
    /// refused, nothing changes); then each value outside [min, max] or non-finite is
    /// discarded (reported, not applied) and the others are applied.
    pub fn set(
        &mut self,
        ty: VarType,
        vrs: &[u32],
        values: &[f64],
        phase: Phase,
    ) -> Result<SetReport, ModelError> {
        // Validated in a first pass over the references (no allocation: a host sets inputs
        // every step), applied in a second.
        for vr in vrs {
            let var = &self.vars[self.index_checked(ty, *vr)?];
            match var.causality {
                Causality::Output => {
                    return Err(ModelError::Refused(format!(
                        "'{}' is an output and cannot be set",
                        var.name
                    )))
                }
                Causality::Parameter if phase != Phase::Configuration => {
                    return Err(ModelError::Refused(format!(
                        "'{}' is a fixed parameter and can only be set before the end of initialization mode",
                        var.name
                    )))
                }
                _ => {}
            }
        }
        let mut report = SetReport::default();
        for (vr, v) in vrs.iter().zip(values) {
            let k = self.index_checked(ty, *vr)?;
            let var = self.vars[k];
            if let Some(reason) = refusal(&var, *v) {
                report.discarded.push(format!(
                    "value {v} for '{}' refused ({reason}); keeping {}",
                    var.name, self.values[k]
                ));
            } else {
                if var.causality == Causality::Parameter && self.values[k] != *v {
                    report.parameters_changed = true;
                }
                self.values[k] = *v;
            }
        }
        Ok(report)
    }

    /// Check that `values` (in table order) could be this table's: the right count, inputs
    /// and parameters in range, Integers integral, Booleans 0 or 1.
    pub fn validate(&self, values: &[f64]) -> Result<(), String> {
        if values.len() != self.vars.len() {
            return Err(format!(
                "{} values, the table has {} variables",
                values.len(),
                self.vars.len()
            ));
        }
        for (v, x) in self.vars.iter().zip(values) {
            if v.causality != Causality::Output
                && (v.min.is_some_and(|m| *x < m) || v.max.is_some_and(|m| *x > m))
            {
                return Err(format!("value {x} of '{}' is out of range", v.name));
            }
            let integral = x.fract() == 0.0;
            if (v.ty == VarType::Integer && !integral)
                || (v.ty == VarType::Boolean && *x != 0.0 && *x != 1.0)
            {
                return Err(format!("value {x} of '{}' is not a {:?}", v.name, v.ty));
            }
        }
        Ok(())
    }

    /// Replace all values (validated with [`VariableStore::validate`] first); returns whether
    /// a parameter changed (bitwise).
    pub fn replace(&mut self, values: Vec<f64>) -> Result<bool, String> {
        self.validate(&values)?;
        let changed = self
            .vars
            .iter()
            .zip(self.values.iter().zip(&values))
            .any(|(v, (a, b))| v.causality == Causality::Parameter && a.to_bits() != b.to_bits());
        self.values = values;
        Ok(changed)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fmu::models::closed_loop::variables::{vr, VARIABLES};

    #[test]
    fn set_validates_the_whole_call_then_discards_out_of_range_values() {
        let mut s = VariableStore::new(VARIABLES);
        let t = s.index_of(VarType::Real, vr::TEMPERATURE);
        let e = s.index_of(VarType::Real, vr::ELEVON_CMD);
        // unknown reference: refused, nothing set
        let r = s.set(
            VarType::Real,
            &[vr::TEMPERATURE, 999],
            &[10.0, 1.0],
            Phase::Simulation,
        );
        assert!(matches!(r, Err(ModelError::Refused(m)) if m.contains("value reference 999")));
        assert_eq!(s.at(t), 0.0);
        // an output, a fixed parameter after initialization: refused
        assert!(s
            .set(VarType::Real, &[vr::ALPHA], &[1.0], Phase::Configuration)
            .is_err());
        let r = s.set(
            VarType::Real,
            &[vr::DELTA_DAMPING],
            &[0.5],
            Phase::Simulation,
        );
        assert!(matches!(r, Err(ModelError::Refused(m)) if m.contains("fixed parameter")));
        // out of range: discarded, the other value applied
        let r = s
            .set(
                VarType::Real,
                &[vr::TEMPERATURE, vr::ELEVON_CMD],
                &[6000.0, 0.1],
                Phase::Simulation,
            )
            .unwrap();
        assert_eq!(r.discarded.len(), 1);
        assert_eq!(
            r.discarded[0],
            "value 6000 for 'temperature' refused (above the maximum 5000: outside [0, 5000]); keeping 0"
        );
        assert!(!r.parameters_changed);
        assert_eq!((s.at(t), s.at(e)), (0.0, 0.1));
        // the reason given is the actual one: below the minimum, or not a number at all
        let r = s
            .set(
                VarType::Real,
                &[vr::TEMPERATURE, vr::TEMPERATURE, vr::TEMPERATURE],
                &[-1.5, f64::NAN, f64::INFINITY],
                Phase::Simulation,
            )
            .unwrap();
        assert_eq!(
            r.discarded,
            vec![
                "value -1.5 for 'temperature' refused (below the minimum 0: outside [0, 5000]); keeping 0",
                "value NaN for 'temperature' refused (not a finite number); keeping 0",
                "value inf for 'temperature' refused (not a finite number); keeping 0",
            ]
        );
        assert!(!r.discarded.iter().any(|m| m.contains("or non-finite")));
        let r = s
            .set(
                VarType::Real,
                &[vr::DELTA_DAMPING],
                &[0.5],
                Phase::Configuration,
            )
            .unwrap();
        assert!(r.parameters_changed);
    }

    #[test]
    fn validate_refuses_wrong_counts_ranges_and_types() {
        let s = VariableStore::new(VARIABLES);
        let good = s.values().to_vec();
        assert_eq!(s.validate(&good), Ok(()));
        assert!(s.validate(&good[1..]).is_err());
        let with = |k: usize, x: f64| {
            let mut v = good.clone();
            v[k] = x;
            s.validate(&v).unwrap_err()
        };
        let t = s.index_of(VarType::Real, vr::TEMPERATURE);
        assert!(with(t, 6000.0).contains("out of range"));
        let i = s.index_of(VarType::Integer, vr::SCHEDULING);
        assert!(with(i, 0.5).contains("Integer"));
        let b = s.index_of(VarType::Boolean, vr::CONTROLLER_ENABLED);
        assert!(with(b, 2.0).contains("Boolean"));
    }
}
