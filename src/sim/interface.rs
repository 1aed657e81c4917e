//! The FMU interfaces: ONE variable table per FMU (names, value references, types,
//! causality, variability, units, start/min/max, descriptions, direct-feedthrough
//! dependencies). The FMU boundary (`fmi/`) reads these tables at run time, the packager
//! generates `modelDescription.xml` from them, and the GUID is a hash of the table and the
//! controller bytes, so the three can never disagree.
//!
//! Value references are an interface: they are stable across versions (a change bumps
//! [`INTERFACE_VERSION`]). Reals use 0..99, Integers 100..199, Booleans 200..299.

use sha2::{Digest, Sha256};

/// Version of the variable interface (names, value references, types, units).
pub const INTERFACE_VERSION: u32 = 1;

/// FMI base type of a variable.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum VarType {
    Real,
    Integer,
    Boolean,
}

/// FMI causality.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Causality {
    Parameter,
    Input,
    Output,
}

/// FMI variability.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Variability {
    Fixed,
    Continuous,
    Discrete,
}

/// One scalar variable.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VarDef {
    pub name: &'static str,
    pub vr: u32,
    pub ty: VarType,
    pub causality: Causality,
    pub variability: Variability,
    /// Declared type in TypeDefinitions (carries quantity, unit, display unit).
    pub declared_type: Option<&'static str>,
    /// Unit (must be one of [`UNITS`]).
    pub unit: Option<&'static str>,
    /// Start value (Boolean: 0/1); `None` for outputs (initial = calculated).
    pub start: Option<f64>,
    pub min: Option<f64>,
    pub max: Option<f64>,
    pub description: &'static str,
    /// For outputs: the inputs they depend on directly (direct feedthrough).
    pub depends_on: &'static [&'static str],
}

/// Which FMU.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Variant {
    /// `HypersonicLPV`: the closed loop.
    ClosedLoop,
    /// `HypersonicLPVController`: the scheduled controller alone.
    Controller,
}

/// Value references of the closed-loop FMU.
pub mod vr {
    pub const TEMPERATURE: u32 = 0;
    pub const ELEVON_CMD: u32 = 1;
    pub const DELTA_DAMPING: u32 = 2;
    pub const DELTA_FREQUENCY: u32 = 3;
    pub const DELTA_MODE_SHAPE: u32 = 4;
    pub const ALPHA: u32 = 10;
    pub const ALPHA_DESIRED: u32 = 11;
    pub const ALPHA_MEASURED: u32 = 12;
    pub const ELEVON: u32 = 13;
    pub const CONTROLLER_CMD: u32 = 14;
    pub const MODE_FREQUENCY: u32 = 15;
    pub const MODE_DAMPING: u32 = 16;
    pub const PITCH_RATE: u32 = 17;
    pub const PITCH_ANGLE: u32 = 18;
    pub const VELOCITY: u32 = 19;
    pub const ALTITUDE: u32 = 20;
    pub const SCHEDULING: u32 = 100;
    pub const CONTROLLER_ENABLED: u32 = 200;
}

/// Value references of the controller-only FMU.
pub mod vr_controller {
    pub const TEMPERATURE: u32 = 0;
    pub const ALPHA_MEASURED: u32 = 1;
    pub const ALPHA_DESIRED: u32 = 2;
    pub const CONTROLLER_CMD: u32 = 10;
    pub const SCHEDULING: u32 = 100;
}

/// Temperature range of the FMU input (degF), the controller's scheduling box.
pub const T_RANGE: (f64, f64) = (0.0, 5000.0);
/// Range of the outer-loop elevon command (rad), SPEC 5.
pub const ELEVON_CMD_RANGE: (f64, f64) = (-0.5, 0.5);

#[allow(clippy::too_many_arguments)]
const fn var(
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

use Causality::{Input, Output, Parameter};
use VarType::{Boolean, Integer, Real};
use Variability::{Continuous, Fixed};

const fn output(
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
        Real,
        Output,
        Continuous,
        declared_type,
        unit,
        None,
        None,
        None,
        description,
        depends_on,
    )
}

/// The closed-loop FMU's variables (SPEC 5 table), in modelDescription order.
pub fn closed_loop_variables() -> Vec<VarDef> {
    vec![
        var("temperature", vr::TEMPERATURE, Real, Input, Continuous, Some("Temperature"), Some("degF"),
            Some(0.0), Some(T_RANGE.0), Some(T_RANGE.1),
            "Structural temperature, the scheduling parameter (held over a communication step)", &[]),
        var("elevon_cmd", vr::ELEVON_CMD, Real, Input, Continuous, Some("Angle"), Some("rad"),
            Some(0.0), Some(ELEVON_CMD_RANGE.0), Some(ELEVON_CMD_RANGE.1),
            "d: outer-loop elevon command (perturbation about trim, held over a communication step)", &[]),
        var("controller_enabled", vr::CONTROLLER_ENABLED, Boolean, Parameter, Fixed, None, None,
            Some(1.0), None, None, "true: closed loop with K(T); false: open loop (u = 0)", &[]),
        var("scheduling", vr::SCHEDULING, Integer, Parameter, Fixed, None, None,
            Some(0.0), Some(0.0), Some(2.0),
            "0 = LPV (scheduled on temperature), 1 = frozen at T = 0, 2 = frozen at T = 5000", &[]),
        var("delta_damping", vr::DELTA_DAMPING, Real, Parameter, Fixed, Some("Uncertainty"), None,
            Some(0.0), Some(-1.0), Some(1.0),
            "delta1: real error on the real part r of the elastic poles, scaled by the design's damping level", &[]),
        var("delta_frequency", vr::DELTA_FREQUENCY, Real, Parameter, Fixed, Some("Uncertainty"), None,
            Some(0.0), Some(-1.0), Some(1.0),
            "delta2: real error on the imaginary part i of the elastic poles, scaled by the design's frequency level", &[]),
        var("delta_mode_shape", vr::DELTA_MODE_SHAPE, Real, Parameter, Fixed, Some("Uncertainty"), None,
            Some(0.0), Some(-1.0), Some(1.0),
            "real gain error on alpha_meas = (1 + W_c delta) alpha, scaled by the design's W_c", &[]),
        output("alpha", vr::ALPHA, Some("Angle"), Some("rad"), "true angle of attack (perturbation about trim)", &[]),
        output("alpha_desired", vr::ALPHA_DESIRED, Some("Angle"), Some("rad"), "desired-model response", &[]),
        output("alpha_measured", vr::ALPHA_MEASURED, Some("Angle"), Some("rad"), "alpha as the controller sees it", &[]),
        output("elevon", vr::ELEVON, Some("Angle"), Some("rad"),
            "inner-loop elevon command v = d + u (drives P = P_r + P_e)", &["temperature", "elevon_cmd"]),
        output("controller_cmd", vr::CONTROLLER_CMD, Some("Angle"), Some("rad"), "u, the controller output", &["temperature"]),
        output("mode_frequency", vr::MODE_FREQUENCY, Some("Frequency"), Some("Hz"),
            "elastic-mode natural frequency at the current T and delta", &["temperature"]),
        output("mode_damping", vr::MODE_DAMPING, None, None, "elastic-mode damping ratio at the current T and delta", &["temperature"]),
        output("pitch_rate", vr::PITCH_RATE, Some("AngularVelocity"), Some("rad/s"), "q (perturbation)", &[]),
        output("pitch_angle", vr::PITCH_ANGLE, Some("Angle"), Some("rad"), "theta (perturbation)", &[]),
        output("velocity", vr::VELOCITY, Some("Velocity"), Some("ft/s"), "V (perturbation)", &[]),
        output("altitude", vr::ALTITUDE, Some("Length"), Some("ft"),
            "h (perturbation; a declared marginal state that drifts linearly after a step)", &[]),
    ]
}

/// The controller-only FMU's variables.
pub fn controller_variables() -> Vec<VarDef> {
    vec![
        var(
            "temperature",
            vr_controller::TEMPERATURE,
            Real,
            Input,
            Continuous,
            Some("Temperature"),
            Some("degF"),
            Some(0.0),
            Some(T_RANGE.0),
            Some(T_RANGE.1),
            "Structural temperature, the scheduling parameter",
            &[],
        ),
        var(
            "alpha_measured",
            vr_controller::ALPHA_MEASURED,
            Real,
            Input,
            Continuous,
            Some("Angle"),
            Some("rad"),
            Some(0.0),
            None,
            None,
            "measured angle of attack (perturbation), y1",
            &[],
        ),
        var(
            "alpha_desired",
            vr_controller::ALPHA_DESIRED,
            Real,
            Input,
            Continuous,
            Some("Angle"),
            Some("rad"),
            Some(0.0),
            None,
            None,
            "desired-model angle of attack, y2",
            &[],
        ),
        var(
            "scheduling",
            vr_controller::SCHEDULING,
            Integer,
            Parameter,
            Fixed,
            None,
            None,
            Some(0.0),
            Some(0.0),
            Some(2.0),
            "0 = LPV (scheduled on temperature), 1 = frozen at T = 0, 2 = frozen at T = 5000",
            &[],
        ),
        output(
            "controller_cmd",
            vr_controller::CONTROLLER_CMD,
            Some("Angle"),
            Some("rad"),
            "u, the controller output (adds to the elevon command)",
            &["temperature", "alpha_measured", "alpha_desired"],
        ),
    ]
}

impl Variant {
    /// The FMI modelIdentifier (also the shared library's name).
    pub fn model_identifier(self) -> &'static str {
        match self {
            Variant::ClosedLoop => "HypersonicLPV",
            Variant::Controller => "HypersonicLPVController",
        }
    }
    /// The variable table.
    pub fn variables(self) -> Vec<VarDef> {
        match self {
            Variant::ClosedLoop => closed_loop_variables(),
            Variant::Controller => controller_variables(),
        }
    }
    /// One-line description.
    pub fn description(self) -> &'static str {
        match self {
            Variant::ClosedLoop => "Flexible hypersonic vehicle inner loop (Mach 8 linearization) with the gain-scheduled LPV H-infinity controller K(T); linear, unsaturated, perturbations about trim",
            Variant::Controller => "Gain-scheduled LPV H-infinity controller K(T) alone (inputs alpha_measured, alpha_desired, temperature; output controller_cmd)",
        }
    }
    /// Both variants.
    pub fn all() -> [Variant; 2] {
        [Variant::ClosedLoop, Variant::Controller]
    }
}

/// Display units: (unit, display unit, factor) with display = factor * value.
pub const DEG_PER_RAD: f64 = 180.0 / std::f64::consts::PI;

/// Unit definitions: (name, SI base exponents as (symbol, exponent), factor, offset,
/// display unit (name, factor)). FMI: value_SI = factor * value + offset.
pub struct UnitDef {
    pub name: &'static str,
    pub base: &'static [(&'static str, i32)],
    pub factor: f64,
    pub offset: f64,
    pub display: Option<(&'static str, f64)>,
}

/// The units of both FMUs (SPEC 5): degF as K with factor 5/9 and offset 255.372222
/// (0 degF = 459.67 * 5/9 K), ft as m with factor 0.3048 (exact by definition), rad with a
/// deg display unit, Hz as s^-1.
pub const UNITS: &[UnitDef] = &[
    UnitDef {
        name: "degF",
        base: &[("K", 1)],
        factor: 5.0 / 9.0,
        offset: 255.372222,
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
];

/// A type definition: (name, quantity, unit, display unit, min, max).
pub type TypeDef = (
    &'static str,
    &'static str,
    Option<&'static str>,
    Option<&'static str>,
    Option<f64>,
    Option<f64>,
);

/// Type definitions.
pub const TYPES: &[TypeDef] = &[
    (
        "Temperature",
        "ThermodynamicTemperature",
        Some("degF"),
        None,
        None,
        None,
    ),
    ("Angle", "Angle", Some("rad"), Some("deg"), None, None),
    (
        "AngularVelocity",
        "AngularVelocity",
        Some("rad/s"),
        Some("deg/s"),
        None,
        None,
    ),
    ("Velocity", "Velocity", Some("ft/s"), None, None, None),
    ("Length", "Length", Some("ft"), None, None, None),
    ("Frequency", "Frequency", Some("Hz"), None, None, None),
    (
        "Uncertainty",
        "Dimensionless",
        None,
        None,
        Some(-1.0),
        Some(1.0),
    ),
];

/// Log categories: (name, description).
pub const LOG_CATEGORIES: &[(&str, &str)] = &[
    ("logStatusWarning", "Warnings"),
    (
        "logStatusDiscard",
        "Refused input values (out of range or non-finite): fmi2Discard",
    ),
    (
        "logStatusError",
        "Errors: wrong state, NULL pointers, unknown value references, bad resources",
    ),
    (
        "logStatusFatal",
        "Fatal errors (internal failures caught at the boundary)",
    ),
    ("logCalls", "Every fmi2 call (debug)"),
];

/// DefaultExperiment (start, stop, step), SPEC 5.
pub const DEFAULT_EXPERIMENT: (f64, f64, f64) = (0.0, 10.0, 1e-3);

fn fmt_f(v: f64) -> String {
    // shortest round-trip representation; FMI wants xs:double
    let s = format!("{v:?}");
    s.replace("inf", "INF")
}

/// Canonical text of a variable table (what the GUID hashes).
pub fn canonical_table(variant: Variant) -> String {
    let mut s = format!(
        "hyperlpv FMU interface {INTERFACE_VERSION} {}\n",
        variant.model_identifier()
    );
    let o = |v: Option<f64>| v.map_or("-".to_string(), fmt_f);
    for v in variant.variables() {
        s.push_str(&format!(
            "{}|{}|{:?}|{:?}|{:?}|{}|{}|{}|{}|{}|{}\n",
            v.name,
            v.vr,
            v.ty,
            v.causality,
            v.variability,
            v.declared_type.unwrap_or("-"),
            v.unit.unwrap_or("-"),
            o(v.start),
            o(v.min),
            o(v.max),
            v.depends_on.join(",")
        ));
    }
    s
}

/// SHA-256 of bytes, lower-case hex.
pub fn sha256_hex(bytes: &[u8]) -> String {
    let d = Sha256::digest(bytes);
    d.iter().map(|b| format!("{b:02x}")).collect()
}

/// The GUID: SHA-256 of the canonical variable table and the controller bytes' SHA-256,
/// formatted as `{8-4-4-4-12}` from its first 16 bytes.
pub fn guid(variant: Variant, controller_bytes: &[u8]) -> String {
    let mut h = Sha256::new();
    h.update(canonical_table(variant).as_bytes());
    h.update(b"controller sha256 ");
    h.update(sha256_hex(controller_bytes).as_bytes());
    let d = h.finalize();
    let x: String = d.iter().take(16).map(|b| format!("{b:02x}")).collect();
    format!(
        "{{{}-{}-{}-{}-{}}}",
        &x[0..8],
        &x[8..12],
        &x[12..16],
        &x[16..20],
        &x[20..32]
    )
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// What the packager records about the build in modelDescription.xml.
#[derive(Debug, Clone)]
pub struct GenerationInfo {
    pub tool: String,
    /// ISO 8601 UTC date-time, e.g. 2026-12-13T06:00:00Z.
    pub date_time: String,
    pub version: String,
}

/// The generated `modelDescription.xml` of `variant` for a controller file's bytes.
pub fn model_description(
    variant: Variant,
    controller_bytes: &[u8],
    info: &GenerationInfo,
) -> String {
    let vars = variant.variables();
    let mut x = String::new();
    x.push_str("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    x.push_str(&format!(
        "<fmiModelDescription fmiVersion=\"2.0\" modelName=\"{id}\" guid=\"{guid}\" description=\"{desc}\" \
         version=\"{ver}\" generationTool=\"{tool}\" generationDateAndTime=\"{dt}\" \
         variableNamingConvention=\"flat\" numberOfEventIndicators=\"0\">\n",
        id = variant.model_identifier(),
        guid = guid(variant, controller_bytes),
        desc = esc(variant.description()),
        ver = esc(&info.version),
        tool = esc(&info.tool),
        dt = esc(&info.date_time),
    ));
    x.push_str(&format!(
        "  <CoSimulation modelIdentifier=\"{}\" needsExecutionTool=\"false\" \
         canHandleVariableCommunicationStepSize=\"true\" canInterpolateInputs=\"false\" \
         maxOutputDerivativeOrder=\"0\" canRunAsynchronuously=\"false\" \
         canBeInstantiatedOnlyOncePerProcess=\"false\" canNotUseMemoryManagementFunctions=\"true\" \
         canGetAndSetFMUstate=\"true\" canSerializeFMUstate=\"true\" \
         providesDirectionalDerivative=\"false\"/>\n",
        variant.model_identifier()
    ));
    // units actually used
    x.push_str("  <UnitDefinitions>\n");
    for u in UNITS {
        x.push_str(&format!(
            "    <Unit name=\"{}\">\n      <BaseUnit",
            esc(u.name)
        ));
        for (sym, e) in u.base {
            x.push_str(&format!(" {sym}=\"{e}\""));
        }
        if u.factor != 1.0 {
            x.push_str(&format!(" factor=\"{}\"", fmt_f(u.factor)));
        }
        if u.offset != 0.0 {
            x.push_str(&format!(" offset=\"{}\"", fmt_f(u.offset)));
        }
        x.push_str("/>\n");
        if let Some((d, f)) = u.display {
            x.push_str(&format!(
                "      <DisplayUnit name=\"{}\" factor=\"{}\"/>\n",
                esc(d),
                fmt_f(f)
            ));
        }
        x.push_str("    </Unit>\n");
    }
    x.push_str("  </UnitDefinitions>\n  <TypeDefinitions>\n");
    for (name, q, unit, disp, min, max) in TYPES {
        x.push_str(&format!(
            "    <SimpleType name=\"{name}\">\n      <Real quantity=\"{q}\""
        ));
        if let Some(u) = unit {
            x.push_str(&format!(" unit=\"{}\"", esc(u)));
        }
        if let Some(d) = disp {
            x.push_str(&format!(" displayUnit=\"{}\"", esc(d)));
        }
        if let Some(v) = min {
            x.push_str(&format!(" min=\"{}\"", fmt_f(*v)));
        }
        if let Some(v) = max {
            x.push_str(&format!(" max=\"{}\"", fmt_f(*v)));
        }
        x.push_str("/>\n    </SimpleType>\n");
    }
    x.push_str("  </TypeDefinitions>\n  <LogCategories>\n");
    for (n, d) in LOG_CATEGORIES {
        x.push_str(&format!(
            "    <Category name=\"{n}\" description=\"{}\"/>\n",
            esc(d)
        ));
    }
    x.push_str("  </LogCategories>\n");
    let (t0, t1, dt) = DEFAULT_EXPERIMENT;
    x.push_str(&format!(
        "  <DefaultExperiment startTime=\"{}\" stopTime=\"{}\" stepSize=\"{}\"/>\n",
        fmt_f(t0),
        fmt_f(t1),
        fmt_f(dt)
    ));
    x.push_str(&format!(
        "  <VendorAnnotations>\n    <Tool name=\"hyperlpv\">\n      <Interface version=\"{INTERFACE_VERSION}\" \
         controllerFile=\"resources/controller.json\" controllerSha256=\"{}\"/>\n    </Tool>\n  </VendorAnnotations>\n",
        sha256_hex(controller_bytes)
    ));
    x.push_str("  <ModelVariables>\n");
    for (k, v) in vars.iter().enumerate() {
        let caus = match v.causality {
            Causality::Parameter => "parameter",
            Causality::Input => "input",
            Causality::Output => "output",
        };
        let var = match v.variability {
            Variability::Fixed => "fixed",
            Variability::Continuous => "continuous",
            Variability::Discrete => "discrete",
        };
        x.push_str(&format!(
            "    <!-- index {} -->\n    <ScalarVariable name=\"{}\" valueReference=\"{}\" description=\"{}\" causality=\"{caus}\" variability=\"{var}\"",
            k + 1,
            esc(v.name),
            v.vr,
            esc(v.description)
        ));
        if v.causality == Causality::Parameter {
            x.push_str(" initial=\"exact\"");
        }
        x.push_str(">\n      ");
        match v.ty {
            VarType::Real => {
                x.push_str("<Real");
                if let Some(t) = v.declared_type {
                    x.push_str(&format!(" declaredType=\"{t}\""));
                }
                if let Some(u) = v.unit {
                    x.push_str(&format!(" unit=\"{}\"", esc(u)));
                }
                if let Some(m) = v.min {
                    x.push_str(&format!(" min=\"{}\"", fmt_f(m)));
                }
                if let Some(m) = v.max {
                    x.push_str(&format!(" max=\"{}\"", fmt_f(m)));
                }
                if let Some(s) = v.start {
                    x.push_str(&format!(" start=\"{}\"", fmt_f(s)));
                }
                x.push_str("/>\n");
            }
            VarType::Integer => {
                x.push_str("<Integer");
                if let Some(m) = v.min {
                    x.push_str(&format!(" min=\"{}\"", m as i64));
                }
                if let Some(m) = v.max {
                    x.push_str(&format!(" max=\"{}\"", m as i64));
                }
                if let Some(s) = v.start {
                    x.push_str(&format!(" start=\"{}\"", s as i64));
                }
                x.push_str("/>\n");
            }
            VarType::Boolean => {
                x.push_str("<Boolean");
                if let Some(s) = v.start {
                    x.push_str(&format!(
                        " start=\"{}\"",
                        if s != 0.0 { "true" } else { "false" }
                    ));
                }
                x.push_str("/>\n");
            }
        }
        x.push_str("    </ScalarVariable>\n");
    }
    x.push_str("  </ModelVariables>\n  <ModelStructure>\n    <Outputs>\n");
    let index_of = |name: &str| {
        vars.iter()
            .position(|v| v.name == name)
            .map(|k| k + 1)
            .expect("dependency names a variable of the table")
    };
    let outputs: Vec<(usize, &VarDef)> = vars
        .iter()
        .enumerate()
        .filter(|(_, v)| v.causality == Causality::Output)
        .map(|(k, v)| (k + 1, v))
        .collect();
    for (idx, v) in &outputs {
        let deps: Vec<String> = v
            .depends_on
            .iter()
            .map(|d| index_of(d).to_string())
            .collect();
        x.push_str(&format!(
            "      <Unknown index=\"{idx}\" dependencies=\"{}\"/>\n",
            deps.join(" ")
        ));
    }
    x.push_str("    </Outputs>\n    <InitialUnknowns>\n");
    for (idx, _) in &outputs {
        // dependencies omitted: may depend on every known (inputs and parameters) at init
        x.push_str(&format!("      <Unknown index=\"{idx}\"/>\n"));
    }
    x.push_str("    </InitialUnknowns>\n  </ModelStructure>\n</fmiModelDescription>\n");
    x
}

/// The interface as Markdown (checked in as `modelDescription/interface.md`; a unit test
/// keeps the two equal, `HYPERLPV_BLESS=1` rewrites the file).
pub fn interface_markdown() -> String {
    let mut m = format!(
        "# FMU interface (version {INTERFACE_VERSION})\n\n\
         Generated from `src/sim/interface.rs` (the single source of truth; `modelDescription.xml` is \
         generated from the same table by `hyperlpv fmu`). Value references are stable; a change \
         bumps the interface version.\n"
    );
    let o = |v: Option<f64>| v.map_or(String::new(), |x| format!("{x}"));
    for variant in Variant::all() {
        m.push_str(&format!(
            "\n## {}\n\n{}\n\n| name | vr | type | causality | variability | unit | start | min | max | feedthrough from |\n|---|---|---|---|---|---|---|---|---|---|\n",
            variant.model_identifier(),
            variant.description()
        ));
        for v in variant.variables() {
            m.push_str(&format!(
                "| {} | {} | {:?} | {:?} | {:?} | {} | {} | {} | {} | {} |\n",
                v.name,
                v.vr,
                v.ty,
                v.causality,
                v.variability,
                v.unit.unwrap_or("-"),
                o(v.start),
                o(v.min),
                o(v.max),
                v.depends_on.join(", ")
            ));
        }
    }
    m
}

/// Look up a variable by value reference and type.
pub fn find(vars: &[VarDef], ty: VarType, vr: u32) -> Option<&VarDef> {
    vars.iter().find(|v| v.ty == ty && v.vr == vr)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn value_references_unique_per_type_and_names_unique() {
        for variant in Variant::all() {
            let vars = variant.variables();
            for (i, a) in vars.iter().enumerate() {
                for b in &vars[i + 1..] {
                    assert_ne!(a.name, b.name);
                    assert!(!(a.ty == b.ty && a.vr == b.vr), "{} {}", a.name, b.name);
                }
                assert!(a.unit.is_none_or(|u| UNITS.iter().any(|d| d.name == u)));
                for d in a.depends_on {
                    let dep = vars
                        .iter()
                        .find(|v| v.name == *d)
                        .expect("dependency exists");
                    assert_eq!(dep.causality, Causality::Input);
                }
            }
        }
    }

    #[test]
    fn guid_depends_on_controller_and_variant() {
        let g1 = guid(Variant::ClosedLoop, b"{}");
        assert_eq!(g1.len(), 38);
        assert_ne!(g1, guid(Variant::ClosedLoop, b"{ }"));
        assert_ne!(g1, guid(Variant::Controller, b"{}"));
        assert_eq!(g1, guid(Variant::ClosedLoop, b"{}"));
    }

    #[test]
    fn checked_in_interface_doc_is_up_to_date() {
        let path =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("modelDescription/interface.md");
        let want = interface_markdown();
        if std::env::var_os("HYPERLPV_BLESS").is_some() {
            std::fs::write(&path, &want).unwrap();
        }
        let have = std::fs::read_to_string(&path).unwrap_or_default();
        assert_eq!(
            have, want,
            "modelDescription/interface.md is stale: rerun with HYPERLPV_BLESS=1"
        );
    }

    #[test]
    fn degf_offset_is_zero_fahrenheit_in_kelvin() {
        let u = UNITS.iter().find(|u| u.name == "degF").unwrap();
        assert!((u.offset - 459.67 * 5.0 / 9.0).abs() < 1e-6);
    }
}
