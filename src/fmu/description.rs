//! The typed `modelDescription.xml` (FMI 2.0 co-simulation) of a model, built from its
//! variable table and the shared unit/type definitions, and serialized with quick-xml (whose
//! escaper is the only one used for the FMU's XML and HTML).

use quick_xml::events::{BytesDecl, BytesText, Event};
use quick_xml::Writer;

use super::guid::{fmt_f, guid, sha256_hex};
use super::model::ModelInfo;
use super::variables::{
    Causality, TypeDef, UnitDef, VarDef, VarType, Variability, INTERFACE_VERSION, TYPES, UNITS,
};
use super::{CONTROLLER_FILE, DEFAULT_EXPERIMENT, LOG_CATEGORIES};

/// What the packager records about the build in modelDescription.xml.
#[derive(Debug, Clone)]
pub struct GenerationInfo {
    /// The generating tool and its revision.
    pub tool: String,
    /// ISO 8601 UTC date-time, e.g. 2026-12-13T06:00:00Z.
    pub date_time: String,
    /// Version of the model (the crate version).
    pub version: String,
}

/// `<CoSimulation>` capability flags.
#[derive(Debug, Clone, PartialEq)]
pub struct CoSimulation {
    /// modelIdentifier: the shared library's base name.
    pub model_identifier: String,
    /// needsExecutionTool.
    pub needs_execution_tool: bool,
    /// canHandleVariableCommunicationStepSize.
    pub can_handle_variable_communication_step_size: bool,
    /// canInterpolateInputs.
    pub can_interpolate_inputs: bool,
    /// maxOutputDerivativeOrder.
    pub max_output_derivative_order: u32,
    /// canRunAsynchronuously (the standard's spelling).
    pub can_run_asynchronuously: bool,
    /// canBeInstantiatedOnlyOncePerProcess.
    pub can_be_instantiated_only_once_per_process: bool,
    /// canNotUseMemoryManagementFunctions.
    pub can_not_use_memory_management_functions: bool,
    /// canGetAndSetFMUstate.
    pub can_get_and_set_fmu_state: bool,
    /// canSerializeFMUstate.
    pub can_serialize_fmu_state: bool,
    /// providesDirectionalDerivative.
    pub provides_directional_derivative: bool,
}

/// The start/min/max and type attributes of a ScalarVariable.
#[derive(Debug, Clone, PartialEq)]
pub enum TypedValue {
    /// A Real variable.
    Real {
        /// declaredType (a TypeDefinitions entry).
        declared_type: Option<String>,
        /// unit.
        unit: Option<String>,
        /// min.
        min: Option<f64>,
        /// max.
        max: Option<f64>,
        /// start (None for calculated outputs).
        start: Option<f64>,
    },
    /// An Integer variable.
    Integer {
        /// min.
        min: Option<i64>,
        /// max.
        max: Option<i64>,
        /// start.
        start: Option<i64>,
    },
    /// A Boolean variable.
    Boolean {
        /// start.
        start: Option<bool>,
    },
}

/// `<ScalarVariable>`.
#[derive(Debug, Clone, PartialEq)]
pub struct ScalarVariable {
    /// name.
    pub name: String,
    /// valueReference.
    pub value_reference: u32,
    /// description.
    pub description: String,
    /// causality.
    pub causality: Causality,
    /// variability.
    pub variability: Variability,
    /// `initial="exact"` (parameters).
    pub initial_exact: bool,
    /// The type element with its attributes.
    pub value: TypedValue,
}

/// `<Unknown>` of ModelStructure: 1-based index, dependencies (None: not given).
#[derive(Debug, Clone, PartialEq)]
pub struct Unknown {
    /// 1-based index of the variable in ModelVariables.
    pub index: usize,
    /// dependencies (1-based indices; None: not given).
    pub dependencies: Option<Vec<usize>>,
}

/// The whole modelDescription.xml.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelDescription {
    /// modelName.
    pub model_name: String,
    /// guid.
    pub guid: String,
    /// description.
    pub description: String,
    /// Version of the model (the crate version).
    pub version: String,
    /// generationTool.
    pub generation_tool: String,
    /// generationDateAndTime.
    pub generation_date_and_time: String,
    /// The CoSimulation element.
    pub co_simulation: CoSimulation,
    /// UnitDefinitions.
    pub units: Vec<UnitOut>,
    /// TypeDefinitions.
    pub types: Vec<TypeOut>,
    /// LogCategories: (name, description).
    pub log_categories: Vec<(String, String)>,
    /// (start, stop, step).
    pub default_experiment: (f64, f64, f64),
    /// Version of the value-reference interface (an Annotation).
    pub interface_version: u32,
    /// Name of the controller file in resources/ (an Annotation).
    pub controller_file: String,
    /// SHA-256 of the controller file (an Annotation).
    pub controller_sha256: String,
    /// ModelVariables, in value-reference order of the table.
    pub variables: Vec<ScalarVariable>,
    /// ModelStructure/Outputs.
    pub outputs: Vec<Unknown>,
    /// ModelStructure/InitialUnknowns.
    pub initial_unknowns: Vec<Unknown>,
}

/// `<Unit>`.
#[derive(Debug, Clone, PartialEq)]
pub struct UnitOut {
    /// name.
    pub name: String,
    /// BaseUnit exponents: (symbol, exponent).
    pub base: Vec<(String, i32)>,
    /// BaseUnit factor.
    pub factor: f64,
    /// BaseUnit offset.
    pub offset: f64,
    /// DisplayUnit: (name, factor).
    pub display: Option<(String, f64)>,
}

/// `<SimpleType>` with a `<Real>`.
#[derive(Debug, Clone, PartialEq)]
pub struct TypeOut {
    /// name.
    pub name: String,
    /// quantity.
    pub quantity: String,
    /// unit.
    pub unit: Option<String>,
    /// displayUnit.
    pub display_unit: Option<String>,
    /// min.
    pub min: Option<f64>,
    /// max.
    pub max: Option<f64>,
}

impl From<&UnitDef> for UnitOut {
    fn from(u: &UnitDef) -> Self {
        UnitOut {
            name: u.name.into(),
            base: u.base.iter().map(|(s, e)| (s.to_string(), *e)).collect(),
            factor: u.factor,
            offset: u.offset,
            display: u.display.map(|(d, f)| (d.to_string(), f)),
        }
    }
}

impl From<&TypeDef> for TypeOut {
    fn from(t: &TypeDef) -> Self {
        TypeOut {
            name: t.name.into(),
            quantity: t.quantity.into(),
            unit: t.unit.map(String::from),
            display_unit: t.display_unit.map(String::from),
            min: t.min,
            max: t.max,
        }
    }
}

impl From<&VarDef> for ScalarVariable {
    fn from(v: &VarDef) -> Self {
        let value = match v.ty {
            VarType::Real => TypedValue::Real {
                declared_type: v.declared_type.map(String::from),
                unit: v.unit.map(String::from),
                min: v.min,
                max: v.max,
                start: v.start,
            },
            VarType::Integer => TypedValue::Integer {
                min: v.min.map(|m| m as i64),
                max: v.max.map(|m| m as i64),
                start: v.start.map(|s| s as i64),
            },
            VarType::Boolean => TypedValue::Boolean {
                start: v.start.map(|s| s != 0.0),
            },
        };
        ScalarVariable {
            name: v.name.into(),
            value_reference: v.vr,
            description: v.description.into(),
            causality: v.causality,
            variability: v.variability,
            initial_exact: v.causality == Causality::Parameter,
            value,
        }
    }
}

impl ModelDescription {
    /// The description of `model` packaged with `controller_bytes`.
    pub fn new(model: &ModelInfo, controller_bytes: &[u8], info: &GenerationInfo) -> Self {
        let vars = model.variables;
        let index_of = |name: &str| {
            vars.iter()
                .position(|v| v.name == name)
                .map(|k| k + 1)
                .expect("dependency names a variable of the table")
        };
        let outputs: Vec<Unknown> = vars
            .iter()
            .enumerate()
            .filter(|(_, v)| v.causality == Causality::Output)
            .map(|(k, v)| Unknown {
                index: k + 1,
                dependencies: Some(v.depends_on.iter().map(|d| index_of(d)).collect()),
            })
            .collect();
        // initial unknowns: dependencies omitted (may depend on every known at init)
        let initial_unknowns = outputs
            .iter()
            .map(|u| Unknown {
                index: u.index,
                dependencies: None,
            })
            .collect();
        ModelDescription {
            model_name: model.model_identifier.into(),
            guid: guid(model, controller_bytes),
            description: model.description.into(),
            version: info.version.clone(),
            generation_tool: info.tool.clone(),
            generation_date_and_time: info.date_time.clone(),
            co_simulation: CoSimulation {
                model_identifier: model.model_identifier.into(),
                needs_execution_tool: false,
                can_handle_variable_communication_step_size: true,
                can_interpolate_inputs: false,
                max_output_derivative_order: 0,
                can_run_asynchronuously: false,
                can_be_instantiated_only_once_per_process: false,
                can_not_use_memory_management_functions: true,
                can_get_and_set_fmu_state: true,
                can_serialize_fmu_state: true,
                provides_directional_derivative: false,
            },
            units: UNITS.iter().map(UnitOut::from).collect(),
            types: TYPES.iter().map(TypeOut::from).collect(),
            log_categories: LOG_CATEGORIES
                .iter()
                .map(|(n, d)| (n.to_string(), d.to_string()))
                .collect(),
            default_experiment: DEFAULT_EXPERIMENT,
            interface_version: INTERFACE_VERSION,
            controller_file: format!("resources/{CONTROLLER_FILE}"),
            controller_sha256: sha256_hex(controller_bytes),
            variables: vars.iter().map(ScalarVariable::from).collect(),
            outputs,
            initial_unknowns,
        }
    }

    /// Serialize (UTF-8, indented by two spaces).
    pub fn to_xml(&self) -> String {
        let mut w = Writer::new_with_indent(Vec::new(), b' ', 2);
        self.write(&mut w)
            .expect("writing XML into memory cannot fail");
        let mut s = String::from_utf8(w.into_inner()).expect("quick-xml writes UTF-8");
        s.push('\n');
        s
    }

    fn write(&self, w: &mut Writer<Vec<u8>>) -> std::io::Result<()> {
        w.write_event(Event::Decl(BytesDecl::new("1.0", Some("UTF-8"), None)))?;
        let b = |x: bool| if x { "true" } else { "false" };
        let cs = &self.co_simulation;
        w.create_element("fmiModelDescription")
            .with_attributes([
                ("fmiVersion", "2.0"),
                ("modelName", self.model_name.as_str()),
                ("guid", self.guid.as_str()),
                ("description", self.description.as_str()),
                ("version", self.version.as_str()),
                ("generationTool", self.generation_tool.as_str()),
                (
                    "generationDateAndTime",
                    self.generation_date_and_time.as_str(),
                ),
                ("variableNamingConvention", "flat"),
                ("numberOfEventIndicators", "0"),
            ])
            .write_inner_content(|w| {
                let order = cs.max_output_derivative_order.to_string();
                w.create_element("CoSimulation")
                    .with_attributes([
                        ("modelIdentifier", cs.model_identifier.as_str()),
                        ("needsExecutionTool", b(cs.needs_execution_tool)),
                        (
                            "canHandleVariableCommunicationStepSize",
                            b(cs.can_handle_variable_communication_step_size),
                        ),
                        ("canInterpolateInputs", b(cs.can_interpolate_inputs)),
                        ("maxOutputDerivativeOrder", order.as_str()),
                        ("canRunAsynchronuously", b(cs.can_run_asynchronuously)),
                        (
                            "canBeInstantiatedOnlyOncePerProcess",
                            b(cs.can_be_instantiated_only_once_per_process),
                        ),
                        (
                            "canNotUseMemoryManagementFunctions",
                            b(cs.can_not_use_memory_management_functions),
                        ),
                        ("canGetAndSetFMUstate", b(cs.can_get_and_set_fmu_state)),
                        ("canSerializeFMUstate", b(cs.can_serialize_fmu_state)),
                        (
                            "providesDirectionalDerivative",
                            b(cs.provides_directional_derivative),
                        ),
                    ])
                    .write_empty()?;
                self.write_units(w)?;
                self.write_types(w)?;
                w.create_element("LogCategories").write_inner_content(|w| {
                    for (n, d) in &self.log_categories {
                        w.create_element("Category")
                            .with_attributes([("name", n.as_str()), ("description", d.as_str())])
                            .write_empty()?;
                    }
                    Ok(())
                })?;
                let (t0, t1, dt) = self.default_experiment;
                let (t0, t1, dt) = (fmt_f(t0), fmt_f(t1), fmt_f(dt));
                w.create_element("DefaultExperiment")
                    .with_attributes([
                        ("startTime", t0.as_str()),
                        ("stopTime", t1.as_str()),
                        ("stepSize", dt.as_str()),
                    ])
                    .write_empty()?;
                w.create_element("VendorAnnotations")
                    .write_inner_content(|w| {
                        w.create_element("Tool")
                            .with_attribute(("name", "hyperlpv"))
                            .write_inner_content(|w| {
                                let v = self.interface_version.to_string();
                                w.create_element("Interface")
                                    .with_attributes([
                                        ("version", v.as_str()),
                                        ("controllerFile", self.controller_file.as_str()),
                                        ("controllerSha256", self.controller_sha256.as_str()),
                                    ])
                                    .write_empty()?;
                                Ok(())
                            })?;
                        Ok(())
                    })?;
                self.write_variables(w)?;
                self.write_structure(w)
            })?;
        Ok(())
    }

    fn write_units(&self, w: &mut Writer<Vec<u8>>) -> std::io::Result<()> {
        w.create_element("UnitDefinitions")
            .write_inner_content(|w| {
                for u in &self.units {
                    w.create_element("Unit")
                        .with_attribute(("name", u.name.as_str()))
                        .write_inner_content(|w| {
                            let mut attrs: Vec<(String, String)> = u
                                .base
                                .iter()
                                .map(|(s, e)| (s.clone(), e.to_string()))
                                .collect();
                            if u.factor != 1.0 {
                                attrs.push(("factor".into(), fmt_f(u.factor)));
                            }
                            if u.offset != 0.0 {
                                attrs.push(("offset".into(), fmt_f(u.offset)));
                            }
                            w.create_element("BaseUnit")
                                .with_attributes(
                                    attrs.iter().map(|(k, v)| (k.as_str(), v.as_str())),
                                )
                                .write_empty()?;
                            if let Some((d, f)) = &u.display {
                                let f = fmt_f(*f);
                                w.create_element("DisplayUnit")
                                    .with_attributes([("name", d.as_str()), ("factor", f.as_str())])
                                    .write_empty()?;
                            }
                            Ok(())
                        })?;
                }
                Ok(())
            })?;
        Ok(())
    }

    fn write_types(&self, w: &mut Writer<Vec<u8>>) -> std::io::Result<()> {
        w.create_element("TypeDefinitions")
            .write_inner_content(|w| {
                for t in &self.types {
                    w.create_element("SimpleType")
                        .with_attribute(("name", t.name.as_str()))
                        .write_inner_content(|w| {
                            let mut attrs = vec![("quantity", t.quantity.clone())];
                            if let Some(u) = &t.unit {
                                attrs.push(("unit", u.clone()));
                            }
                            if let Some(d) = &t.display_unit {
                                attrs.push(("displayUnit", d.clone()));
                            }
                            if let Some(v) = t.min {
                                attrs.push(("min", fmt_f(v)));
                            }
                            if let Some(v) = t.max {
                                attrs.push(("max", fmt_f(v)));
                            }
                            w.create_element("Real")
                                .with_attributes(attrs.iter().map(|(k, v)| (*k, v.as_str())))
                                .write_empty()?;
                            Ok(())
                        })?;
                }
                Ok(())
            })?;
        Ok(())
    }

    fn write_variables(&self, w: &mut Writer<Vec<u8>>) -> std::io::Result<()> {
        w.create_element("ModelVariables")
            .write_inner_content(|w| {
                for (k, v) in self.variables.iter().enumerate() {
                    w.write_event(Event::Comment(BytesText::from_escaped(format!(
                        " index {} ",
                        k + 1
                    ))))?;
                    let vr = v.value_reference.to_string();
                    let mut attrs = vec![
                        ("name", v.name.as_str()),
                        ("valueReference", vr.as_str()),
                        ("description", v.description.as_str()),
                        ("causality", causality_name(v.causality)),
                        ("variability", variability_name(v.variability)),
                    ];
                    if v.initial_exact {
                        attrs.push(("initial", "exact"));
                    }
                    w.create_element("ScalarVariable")
                        .with_attributes(attrs)
                        .write_inner_content(|w| write_typed(w, &v.value))?;
                }
                Ok(())
            })?;
        Ok(())
    }

    fn write_structure(&self, w: &mut Writer<Vec<u8>>) -> std::io::Result<()> {
        let unknowns = |w: &mut Writer<Vec<u8>>, list: &[Unknown]| -> std::io::Result<()> {
            for u in list {
                let idx = u.index.to_string();
                let deps = u.dependencies.as_ref().map(|d| {
                    d.iter()
                        .map(|k| k.to_string())
                        .collect::<Vec<_>>()
                        .join(" ")
                });
                let mut e = w
                    .create_element("Unknown")
                    .with_attribute(("index", idx.as_str()));
                if let Some(d) = &deps {
                    e = e.with_attribute(("dependencies", d.as_str()));
                }
                e.write_empty()?;
            }
            Ok(())
        };
        w.create_element("ModelStructure")
            .write_inner_content(|w| {
                w.create_element("Outputs")
                    .write_inner_content(|w| unknowns(w, &self.outputs))?;
                w.create_element("InitialUnknowns")
                    .write_inner_content(|w| unknowns(w, &self.initial_unknowns))?;
                Ok(())
            })?;
        Ok(())
    }
}

fn write_typed(w: &mut Writer<Vec<u8>>, value: &TypedValue) -> std::io::Result<()> {
    let mut attrs: Vec<(&str, String)> = Vec::new();
    let tag = match value {
        TypedValue::Real {
            declared_type,
            unit,
            min,
            max,
            start,
        } => {
            if let Some(t) = declared_type {
                attrs.push(("declaredType", t.clone()));
            }
            if let Some(u) = unit {
                attrs.push(("unit", u.clone()));
            }
            for (k, v) in [("min", min), ("max", max), ("start", start)] {
                if let Some(v) = v {
                    attrs.push((k, fmt_f(*v)));
                }
            }
            "Real"
        }
        TypedValue::Integer { min, max, start } => {
            for (k, v) in [("min", min), ("max", max), ("start", start)] {
                if let Some(v) = v {
                    attrs.push((k, v.to_string()));
                }
            }
            "Integer"
        }
        TypedValue::Boolean { start } => {
            if let Some(s) = start {
                attrs.push(("start", s.to_string()));
            }
            "Boolean"
        }
    };
    w.create_element(tag)
        .with_attributes(attrs.iter().map(|(k, v)| (*k, v.as_str())))
        .write_empty()?;
    Ok(())
}

/// FMI name of a causality.
pub fn causality_name(c: Causality) -> &'static str {
    match c {
        Causality::Parameter => "parameter",
        Causality::Input => "input",
        Causality::Output => "output",
    }
}

/// FMI name of a variability.
pub fn variability_name(v: Variability) -> &'static str {
    match v {
        Variability::Fixed => "fixed",
        Variability::Continuous => "continuous",
        Variability::Discrete => "discrete",
    }
}

/// The generated `modelDescription.xml` of `model` for a controller file's bytes.
pub fn model_description(
    model: &ModelInfo,
    controller_bytes: &[u8],
    info: &GenerationInfo,
) -> String {
    ModelDescription::new(model, controller_bytes, info).to_xml()
}
