//! The FMI 2.0 `modelDescription.xml`: raw serde structs (every attribute
//! kept as text), converted into the neutral [`Parts`]: Real is Float64,
//! Integer Int32, an Enumeration's values i64; `ModelStructure` indices
//! (1-based) become 0-based variable indices.

use std::str::FromStr;

use serde::Deserialize;

use crate::import::model::attrs::{parse_u32, Attrs, VarAttrs};
use crate::import::model::common::{
    dependencies, model_identifier, named, validate_default_experiment, validate_each, validate_log_categories,
    validate_unit, RawDefaultExperiment, RawItem, RawLogCategories, RawUnitDefinitions,
};
use crate::import::model::header::{float_attributes, inherit_common, Header, RawHeader};
use crate::import::model::{
    assemble, CoSimulation, DescriptionError, FmiVersion, ModelDescription, ModelExchange, ModelStructure, Parts,
    SimpleType, Unknown, Variability, Variable,
};
use crate::value::{Value, ValueType};

/// Parses and validates an FMI 2.0 description.
pub(crate) fn parse(xml: &str) -> Result<ModelDescription, DescriptionError> {
    let raw: RawModelDescription = quick_xml::de::from_str(xml)?;
    assemble(parts(raw)?)
}

#[derive(Debug, Deserialize)]
struct RawModelDescription {
    #[serde(rename = "@fmiVersion")]
    fmi_version: Option<String>,
    #[serde(rename = "@modelName")]
    model_name: Option<String>,
    #[serde(rename = "@guid")]
    guid: Option<String>,
    #[serde(rename = "@description")]
    description: Option<String>,
    #[serde(rename = "@author")]
    author: Option<String>,
    #[serde(rename = "@version")]
    version: Option<String>,
    #[serde(rename = "@generationTool")]
    generation_tool: Option<String>,
    #[serde(rename = "@generationDateAndTime")]
    generation_date_and_time: Option<String>,
    #[serde(rename = "@numberOfEventIndicators")]
    number_of_event_indicators: Option<String>,
    #[serde(rename = "CoSimulation")]
    co_simulation: Option<RawCoSimulation>,
    #[serde(rename = "ModelExchange")]
    model_exchange: Option<RawModelExchange>,
    #[serde(rename = "UnitDefinitions")]
    unit_definitions: Option<RawUnitDefinitions>,
    #[serde(rename = "TypeDefinitions")]
    type_definitions: Option<RawTypeDefinitions>,
    #[serde(rename = "LogCategories")]
    log_categories: Option<RawLogCategories>,
    #[serde(rename = "DefaultExperiment")]
    default_experiment: Option<RawDefaultExperiment>,
    #[serde(rename = "ModelVariables")]
    model_variables: Option<RawModelVariables>,
    #[serde(rename = "ModelStructure")]
    model_structure: Option<RawModelStructure>,
}

#[derive(Debug, Deserialize)]
struct RawCoSimulation {
    #[serde(rename = "@modelIdentifier")]
    model_identifier: Option<String>,
    #[serde(rename = "@needsExecutionTool")]
    needs_execution_tool: Option<String>,
    #[serde(rename = "@canHandleVariableCommunicationStepSize")]
    can_handle_variable_communication_step_size: Option<String>,
    #[serde(rename = "@canInterpolateInputs")]
    can_interpolate_inputs: Option<String>,
    #[serde(rename = "@maxOutputDerivativeOrder")]
    max_output_derivative_order: Option<String>,
    #[serde(rename = "@canRunAsynchronuously")]
    can_run_asynchronuously: Option<String>,
    #[serde(rename = "@canBeInstantiatedOnlyOncePerProcess")]
    can_be_instantiated_only_once_per_process: Option<String>,
    #[serde(rename = "@canNotUseMemoryManagementFunctions")]
    can_not_use_memory_management_functions: Option<String>,
    #[serde(rename = "@canGetAndSetFMUstate")]
    can_get_and_set_fmu_state: Option<String>,
    #[serde(rename = "@canSerializeFMUstate")]
    can_serialize_fmu_state: Option<String>,
    #[serde(rename = "@providesDirectionalDerivative")]
    provides_directional_derivative: Option<String>,
}

#[derive(Debug, Deserialize)]
struct RawModelExchange {
    #[serde(rename = "@modelIdentifier")]
    model_identifier: Option<String>,
    #[serde(rename = "@needsExecutionTool")]
    needs_execution_tool: Option<String>,
    #[serde(rename = "@completedIntegratorStepNotNeeded")]
    completed_integrator_step_not_needed: Option<String>,
    #[serde(rename = "@canBeInstantiatedOnlyOncePerProcess")]
    can_be_instantiated_only_once_per_process: Option<String>,
    #[serde(rename = "@canNotUseMemoryManagementFunctions")]
    can_not_use_memory_management_functions: Option<String>,
    #[serde(rename = "@canGetAndSetFMUstate")]
    can_get_and_set_fmu_state: Option<String>,
    #[serde(rename = "@canSerializeFMUstate")]
    can_serialize_fmu_state: Option<String>,
    #[serde(rename = "@providesDirectionalDerivative")]
    provides_directional_derivative: Option<String>,
}

#[derive(Debug, Deserialize)]
struct RawTypeDefinitions {
    #[serde(rename = "SimpleType", default)]
    types: Vec<RawSimpleType>,
}

#[derive(Debug, Deserialize)]
struct RawSimpleType {
    #[serde(rename = "@name")]
    name: Option<String>,
    #[serde(rename = "@description")]
    description: Option<String>,
    #[serde(rename = "Real")]
    real: Option<RawTyped>,
    #[serde(rename = "Integer")]
    integer: Option<RawTyped>,
    #[serde(rename = "Boolean")]
    boolean: Option<RawTyped>,
    #[serde(rename = "String")]
    string: Option<RawTyped>,
    #[serde(rename = "Enumeration")]
    enumeration: Option<RawTyped>,
}

/// Attributes of any of `<Real>`, `<Integer>`, ... (all kept as text).
#[derive(Debug, Default, Deserialize)]
struct RawTyped {
    #[serde(rename = "@declaredType")]
    declared_type: Option<String>,
    #[serde(rename = "@quantity")]
    quantity: Option<String>,
    #[serde(rename = "@unit")]
    unit: Option<String>,
    #[serde(rename = "@displayUnit")]
    display_unit: Option<String>,
    #[serde(rename = "@min")]
    min: Option<String>,
    #[serde(rename = "@max")]
    max: Option<String>,
    #[serde(rename = "@nominal")]
    nominal: Option<String>,
    #[serde(rename = "@start")]
    start: Option<String>,
    #[serde(rename = "@derivative")]
    derivative: Option<String>,
    #[serde(rename = "@reinit")]
    reinit: Option<String>,
    #[serde(rename = "Item", default)]
    items: Vec<RawItem>,
}

#[derive(Debug, Deserialize)]
struct RawModelVariables {
    #[serde(rename = "ScalarVariable", default)]
    variables: Vec<RawScalarVariable>,
}

#[derive(Debug, Deserialize)]
struct RawScalarVariable {
    #[serde(rename = "@name")]
    name: Option<String>,
    #[serde(rename = "@valueReference")]
    value_reference: Option<String>,
    #[serde(rename = "@description")]
    description: Option<String>,
    #[serde(rename = "@causality")]
    causality: Option<String>,
    #[serde(rename = "@variability")]
    variability: Option<String>,
    #[serde(rename = "@initial")]
    initial: Option<String>,
    #[serde(rename = "Real")]
    real: Option<RawTyped>,
    #[serde(rename = "Integer")]
    integer: Option<RawTyped>,
    #[serde(rename = "Boolean")]
    boolean: Option<RawTyped>,
    #[serde(rename = "String")]
    string: Option<RawTyped>,
    #[serde(rename = "Enumeration")]
    enumeration: Option<RawTyped>,
}

#[derive(Debug, Default, Deserialize)]
struct RawModelStructure {
    #[serde(rename = "Outputs")]
    outputs: Option<RawUnknowns>,
    #[serde(rename = "Derivatives")]
    derivatives: Option<RawUnknowns>,
    #[serde(rename = "InitialUnknowns")]
    initial_unknowns: Option<RawUnknowns>,
}

#[derive(Debug, Deserialize)]
struct RawUnknowns {
    #[serde(rename = "Unknown", default)]
    unknowns: Vec<RawUnknown>,
}

#[derive(Debug, Deserialize)]
struct RawUnknown {
    #[serde(rename = "@index")]
    index: Option<String>,
    #[serde(rename = "@dependencies")]
    dependencies: Option<String>,
    #[serde(rename = "@dependenciesKind")]
    dependencies_kind: Option<String>,
}

fn parts(raw: RawModelDescription) -> Result<Parts, DescriptionError> {
    let root = Attrs { element: "fmiModelDescription" };
    let fmi_version = root.required("fmiVersion", raw.fmi_version)?;
    let model_name = root.required("modelName", raw.model_name)?;
    let guid = root.required("guid", raw.guid)?;

    if raw.co_simulation.is_none() && raw.model_exchange.is_none() {
        return Err(DescriptionError::NoInterface { scheduled_execution: false });
    }
    let co_simulation = raw.co_simulation.map(validate_co_simulation).transpose()?;
    let model_exchange = raw.model_exchange.map(validate_model_exchange).transpose()?;
    let number_of_event_indicators = root
        .get("numberOfEventIndicators", &raw.number_of_event_indicators, "an unsigned integer", parse_u32)?
        .unwrap_or(0) as usize;

    let unit_definitions = validate_each(raw.unit_definitions.map(|u| u.units), validate_unit)?;
    let type_definitions = validate_each(raw.type_definitions.map(|t| t.types), validate_simple_type)?;
    let log_categories = validate_log_categories(raw.log_categories)?;
    let default_experiment = validate_default_experiment(raw.default_experiment)?;

    let raw_variables =
        raw.model_variables.ok_or(DescriptionError::MissingElement { element: "ModelVariables" })?.variables;
    let count = raw_variables.len();
    let variables = raw_variables
        .into_iter()
        .enumerate()
        .map(|(i, rv)| validate_variable(i, rv, count, &type_definitions))
        .collect::<Result<Vec<_>, _>>()?;

    let raw_structure = raw.model_structure.ok_or(DescriptionError::MissingElement { element: "ModelStructure" })?;
    let model_structure = ModelStructure {
        outputs: validate_unknowns("Outputs", raw_structure.outputs, count)?,
        derivatives: validate_unknowns("Derivatives", raw_structure.derivatives, count)?,
        initial_unknowns: validate_unknowns("InitialUnknowns", raw_structure.initial_unknowns, count)?,
        event_indicators: Vec::new(),
    };
    Ok(Parts {
        fmi: FmiVersion::Fmi2,
        fmi_version,
        model_name,
        token: guid,
        description: raw.description,
        author: raw.author,
        version: raw.version,
        generation_tool: raw.generation_tool,
        generation_date_and_time: raw.generation_date_and_time,
        co_simulation,
        model_exchange,
        number_of_event_indicators: Some(number_of_event_indicators),
        unit_definitions,
        type_definitions,
        log_categories,
        default_experiment,
        variables,
        model_structure,
    })
}

fn validate_co_simulation(cs: RawCoSimulation) -> Result<CoSimulation, DescriptionError> {
    let a = Attrs { element: "CoSimulation" };
    Ok(CoSimulation {
        model_identifier: model_identifier("CoSimulation", cs.model_identifier)?,
        needs_execution_tool: a.flag("needsExecutionTool", &cs.needs_execution_tool)?,
        can_handle_variable_communication_step_size: a
            .flag("canHandleVariableCommunicationStepSize", &cs.can_handle_variable_communication_step_size)?,
        can_interpolate_inputs: a.flag("canInterpolateInputs", &cs.can_interpolate_inputs)?,
        max_output_derivative_order: a.u32("maxOutputDerivativeOrder", &cs.max_output_derivative_order)?.unwrap_or(0),
        can_run_asynchronuously: a.flag("canRunAsynchronuously", &cs.can_run_asynchronuously)?,
        can_be_instantiated_only_once_per_process: a
            .flag("canBeInstantiatedOnlyOncePerProcess", &cs.can_be_instantiated_only_once_per_process)?,
        can_not_use_memory_management_functions: a
            .flag("canNotUseMemoryManagementFunctions", &cs.can_not_use_memory_management_functions)?,
        can_get_and_set_fmu_state: a.flag("canGetAndSetFMUstate", &cs.can_get_and_set_fmu_state)?,
        can_serialize_fmu_state: a.flag("canSerializeFMUstate", &cs.can_serialize_fmu_state)?,
        provides_directional_derivative: a
            .flag("providesDirectionalDerivative", &cs.provides_directional_derivative)?,
        ..CoSimulation::default()
    })
}

fn validate_model_exchange(me: RawModelExchange) -> Result<ModelExchange, DescriptionError> {
    let a = Attrs { element: "ModelExchange" };
    Ok(ModelExchange {
        model_identifier: model_identifier("ModelExchange", me.model_identifier)?,
        needs_execution_tool: a.flag("needsExecutionTool", &me.needs_execution_tool)?,
        needs_completed_integrator_step: !a
            .flag("completedIntegratorStepNotNeeded", &me.completed_integrator_step_not_needed)?,
        can_be_instantiated_only_once_per_process: a
            .flag("canBeInstantiatedOnlyOncePerProcess", &me.can_be_instantiated_only_once_per_process)?,
        can_not_use_memory_management_functions: a
            .flag("canNotUseMemoryManagementFunctions", &me.can_not_use_memory_management_functions)?,
        can_get_and_set_fmu_state: a.flag("canGetAndSetFMUstate", &me.can_get_and_set_fmu_state)?,
        can_serialize_fmu_state: a.flag("canSerializeFMUstate", &me.can_serialize_fmu_state)?,
        provides_directional_derivative: a
            .flag("providesDirectionalDerivative", &me.provides_directional_derivative)?,
        ..ModelExchange::default()
    })
}

/// The neutral type of an FMI 2.0 type element.
fn neutral(t: Fmi2Type) -> ValueType {
    match t {
        Fmi2Type::Real => ValueType::Float64,
        Fmi2Type::Integer => ValueType::Int32,
        Fmi2Type::Boolean => ValueType::Boolean,
        Fmi2Type::String => ValueType::String,
        Fmi2Type::Enumeration => ValueType::Enumeration,
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Fmi2Type {
    Real,
    Integer,
    Boolean,
    String,
    Enumeration,
}

impl Fmi2Type {
    fn name(self) -> &'static str {
        match self {
            Fmi2Type::Real => "Real",
            Fmi2Type::Integer => "Integer",
            Fmi2Type::Boolean => "Boolean",
            Fmi2Type::String => "String",
            Fmi2Type::Enumeration => "Enumeration",
        }
    }
}

/// The one type element of a variable or simple type, with its type.
fn single_type(
    real: Option<RawTyped>,
    integer: Option<RawTyped>,
    boolean: Option<RawTyped>,
    string: Option<RawTyped>,
    enumeration: Option<RawTyped>,
) -> Result<(Fmi2Type, RawTyped), usize> {
    let mut found: Vec<(Fmi2Type, RawTyped)> = [
        (Fmi2Type::Real, real),
        (Fmi2Type::Integer, integer),
        (Fmi2Type::Boolean, boolean),
        (Fmi2Type::String, string),
        (Fmi2Type::Enumeration, enumeration),
    ]
    .into_iter()
    .filter_map(|(t, r)| r.map(|r| (t, r)))
    .collect();
    if found.len() == 1 {
        found.pop().ok_or(0)
    } else {
        Err(found.len())
    }
}

/// Reads a `min`, `max` or `start` of type `t`: an Enumeration's values
/// are i32 in FMI 2.0 (read as Integer), kept as i64 (Int64).
fn read_value(
    a: &VarAttrs<'_>,
    attribute: &'static str,
    text: &Option<String>,
    t: Fmi2Type,
) -> Result<Option<Value>, DescriptionError> {
    match t {
        Fmi2Type::Enumeration => Ok(a.value(attribute, text, ValueType::Int32, "Integer")?.map(|v| match v {
            Value::Int32(x) => Value::Int64(x.into()),
            other => other,
        })),
        other => a.value(attribute, text, neutral(other), other.name()),
    }
}

fn validate_simple_type(i: usize, t: RawSimpleType) -> Result<SimpleType, DescriptionError> {
    let (name, element) = named("SimpleType", i, t.name)?;
    let a = Attrs { element: &element };
    let (fmi2_type, typed) = single_type(t.real, t.integer, t.boolean, t.string, t.enumeration).map_err(|found| {
        DescriptionError::InvalidAttribute {
            element: element.clone(),
            attribute: "(type element)",
            value: format!("{found} type elements"),
            expected: "exactly one of Real, Integer, Boolean, String, Enumeration",
        }
    })?;
    let items = typed
        .items
        .into_iter()
        .map(|item| {
            let item_name = a.required("Item name", item.name)?;
            let value = a.i32("Item value", &item.value)?.ok_or_else(|| DescriptionError::MissingAttribute {
                element: format!("{element} Item \"{item_name}\""),
                attribute: "value",
            })?;
            Ok((item_name, i64::from(value), item.description))
        })
        .collect::<Result<Vec<_>, DescriptionError>>()?;
    let bound = |attribute: &'static str, text: &Option<String>| -> Result<Option<Value>, DescriptionError> {
        match fmi2_type {
            Fmi2Type::Real => Ok(a.f64(attribute, text)?.map(Value::Float64)),
            Fmi2Type::Integer => Ok(a.i32(attribute, text)?.map(Value::Int32)),
            Fmi2Type::Enumeration => Ok(a.i32(attribute, text)?.map(|x| Value::Int64(x.into()))),
            _ => Ok(None),
        }
    };
    Ok(SimpleType {
        name,
        description: t.description,
        value_type: neutral(fmi2_type),
        quantity: typed.quantity,
        unit: typed.unit,
        display_unit: typed.display_unit,
        min: bound("min", &typed.min)?,
        max: bound("max", &typed.max)?,
        nominal: a.f64("nominal", &typed.nominal)?,
        items,
    })
}

fn validate_variable(
    i: usize,
    rv: RawScalarVariable,
    count: usize,
    types: &[SimpleType],
) -> Result<Variable, DescriptionError> {
    let raw_header = RawHeader {
        name: rv.name,
        value_reference: rv.value_reference,
        causality: rv.causality,
        variability: rv.variability,
        initial: rv.initial,
    };
    let header = Header::validate(i, raw_header, false)?;
    let a = header.attrs();
    let (fmi2_type, t) = single_type(rv.real, rv.integer, rv.boolean, rv.string, rv.enumeration)
        .map_err(|found| DescriptionError::VariableType { variable: header.quoted.clone(), found })?;
    let value_type = neutral(fmi2_type);
    let declared = header.declared(types, &t.declared_type, value_type, fmi2_type.name())?;
    let derivative = match a.get("derivative", &t.derivative, "a variable index", |s| u64::from_str(s.trim()).ok())? {
        None => None,
        Some(_) if fmi2_type != Fmi2Type::Real => None,
        Some(d) if d >= 1 && (d as usize) <= count => Some(d as usize - 1),
        Some(d) => return Err(a.invalid("derivative", &d.to_string(), "the 1-based index of a variable")),
    };
    let bound = |attribute: &'static str, text: &Option<String>| -> Result<Option<Value>, DescriptionError> {
        match fmi2_type {
            Fmi2Type::Real | Fmi2Type::Integer | Fmi2Type::Enumeration => read_value(&a, attribute, text, fmi2_type),
            _ => Ok(None),
        }
    };
    let start = match fmi2_type {
        Fmi2Type::String => t.start.clone().map(|s| vec![Value::String(s)]),
        _ => read_value(&a, "start", &t.start, fmi2_type)?.map(|v| vec![v]),
    };
    let mut v = header.variable(value_type, header.variability.unwrap_or(Variability::Continuous), rv.description);
    inherit_common(&mut v, declared, bound("min", &t.min)?, bound("max", &t.max)?, t.quantity);
    if fmi2_type == Fmi2Type::Real {
        float_attributes(&mut v, &a, declared, t.unit, t.display_unit, &t.nominal, &t.reinit)?;
        v.derivative = derivative;
    }
    v.declared_type = t.declared_type;
    v.start = start;
    Ok(v)
}

fn validate_unknowns(
    section: &'static str,
    raw: Option<RawUnknowns>,
    count: usize,
) -> Result<Vec<Unknown>, DescriptionError> {
    let element = format!("ModelStructure/{section}/Unknown");
    raw.map(|r| r.unknowns)
        .unwrap_or_default()
        .into_iter()
        .map(|u| {
            let a = Attrs { element: &element };
            let index_text = a.required("index", u.index)?;
            let index = u64::from_str(index_text.trim()).map_err(|_| DescriptionError::InvalidAttribute {
                element: element.clone(),
                attribute: "index",
                value: index_text.clone(),
                expected: "a 1-based variable index",
            })?;
            if index == 0 || index > count as u64 {
                return Err(DescriptionError::StructureIndexOutOfRange { section, index, count });
            }
            let reference = format!("index {index}");
            let (dependencies, dependencies_kind) =
                dependencies(section, &reference, &u.dependencies, &u.dependencies_kind, |tok| {
                    let d = u64::from_str(tok).map_err(|_| DescriptionError::Dependencies {
                        section,
                        reference: reference.clone(),
                        problem: format!("dependencies entry \"{tok}\" is not an index"),
                    })?;
                    if d == 0 || d > count as u64 {
                        return Err(DescriptionError::DependencyOutOfRange { section, index, dependency: d, count });
                    }
                    Ok(d as usize - 1)
                })?;
            Ok(Unknown { variable: index as usize - 1, dependencies, dependencies_kind })
        })
        .collect()
}
