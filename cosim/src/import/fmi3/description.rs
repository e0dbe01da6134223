//! The FMI 3.0 `modelDescription.xml`: raw serde structs (every attribute
//! kept as text), converted into the neutral [`Parts`]. Variables,
//! type definitions and the model structure are sequences of differently
//! named elements (`<Float64>`, `<Int32>`, ...), read in document order;
//! value references in `derivative`, `<Dimension>` and the model structure
//! become 0-based variable indices.

use std::collections::HashMap;
use std::str::FromStr;

use serde::Deserialize;

use crate::import::model::attrs::{parse_u32, parse_u64, Attrs, VarAttrs};
use crate::import::model::common::{
    dependencies, model_identifier, named, validate_default_experiment, validate_each, validate_log_categories,
    validate_unit, RawDefaultExperiment, RawItem, RawLogCategories, RawUnitDefinitions,
};
use crate::import::model::header::{float_attributes, inherit_common, Header, RawHeader};
use crate::import::model::{
    assemble, Alias, Causality, CoSimulation, DescriptionError, Dimension, FmiVersion, ModelDescription, ModelExchange,
    ModelStructure, Parts, SimpleType, Unknown, Variability, Variable,
};
use crate::value::{Value, ValueType};

/// Parses and validates an FMI 3.0 description.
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
    #[serde(rename = "@instantiationToken")]
    instantiation_token: Option<String>,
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
    #[serde(rename = "ModelExchange")]
    model_exchange: Option<RawInterface>,
    #[serde(rename = "CoSimulation")]
    co_simulation: Option<RawInterface>,
    #[serde(rename = "ScheduledExecution")]
    scheduled_execution: Option<RawInterface>,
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

/// The attributes of `<ModelExchange>`, `<CoSimulation>`, `<ScheduledExecution>`.
#[derive(Debug, Deserialize)]
struct RawInterface {
    #[serde(rename = "@modelIdentifier")]
    model_identifier: Option<String>,
    #[serde(rename = "@needsExecutionTool")]
    needs_execution_tool: Option<String>,
    #[serde(rename = "@canBeInstantiatedOnlyOncePerProcess")]
    can_be_instantiated_only_once_per_process: Option<String>,
    #[serde(rename = "@canGetAndSetFMUState")]
    can_get_and_set_fmu_state: Option<String>,
    #[serde(rename = "@canSerializeFMUState")]
    can_serialize_fmu_state: Option<String>,
    #[serde(rename = "@providesDirectionalDerivatives")]
    provides_directional_derivatives: Option<String>,
    #[serde(rename = "@providesAdjointDerivatives")]
    provides_adjoint_derivatives: Option<String>,
    #[serde(rename = "@providesPerElementDependencies")]
    provides_per_element_dependencies: Option<String>,
    #[serde(rename = "@needsCompletedIntegratorStep")]
    needs_completed_integrator_step: Option<String>,
    #[serde(rename = "@providesEvaluateDiscreteStates")]
    provides_evaluate_discrete_states: Option<String>,
    #[serde(rename = "@canHandleVariableCommunicationStepSize")]
    can_handle_variable_communication_step_size: Option<String>,
    #[serde(rename = "@fixedInternalStepSize")]
    fixed_internal_step_size: Option<String>,
    #[serde(rename = "@maxOutputDerivativeOrder")]
    max_output_derivative_order: Option<String>,
    #[serde(rename = "@recommendedIntermediateInputSmoothness")]
    recommended_intermediate_input_smoothness: Option<String>,
    #[serde(rename = "@providesIntermediateUpdate")]
    provides_intermediate_update: Option<String>,
    #[serde(rename = "@mightReturnEarlyFromDoStep")]
    might_return_early_from_do_step: Option<String>,
    #[serde(rename = "@canReturnEarlyAfterIntermediateUpdate")]
    can_return_early_after_intermediate_update: Option<String>,
    #[serde(rename = "@hasEventMode")]
    has_event_mode: Option<String>,
}

#[derive(Debug, Deserialize)]
struct RawTypeDefinitions {
    #[serde(rename = "$value", default)]
    types: Vec<RawTypeElement>,
}

/// One type definition: its element names its base type.
#[derive(Debug, Deserialize)]
#[allow(clippy::enum_variant_names)] // the element names
enum RawTypeElement {
    Float32Type(RawTypeDefinition),
    Float64Type(RawTypeDefinition),
    Int8Type(RawTypeDefinition),
    UInt8Type(RawTypeDefinition),
    Int16Type(RawTypeDefinition),
    UInt16Type(RawTypeDefinition),
    Int32Type(RawTypeDefinition),
    UInt32Type(RawTypeDefinition),
    Int64Type(RawTypeDefinition),
    UInt64Type(RawTypeDefinition),
    BooleanType(RawTypeDefinition),
    StringType(RawTypeDefinition),
    BinaryType(RawTypeDefinition),
    EnumerationType(RawTypeDefinition),
    ClockType(RawTypeDefinition),
}

#[derive(Debug, Deserialize)]
struct RawTypeDefinition {
    #[serde(rename = "@name")]
    name: Option<String>,
    #[serde(rename = "@description")]
    description: Option<String>,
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
    #[serde(rename = "Item", default)]
    items: Vec<RawItem>,
}

#[derive(Debug, Deserialize)]
struct RawModelVariables {
    #[serde(rename = "$value", default)]
    variables: Vec<RawVariableElement>,
}

/// One variable: its element names its type.
#[derive(Debug, Deserialize)]
enum RawVariableElement {
    Float32(RawVariable),
    Float64(RawVariable),
    Int8(RawVariable),
    UInt8(RawVariable),
    Int16(RawVariable),
    UInt16(RawVariable),
    Int32(RawVariable),
    UInt32(RawVariable),
    Int64(RawVariable),
    UInt64(RawVariable),
    Boolean(RawVariable),
    String(RawVariable),
    Binary(RawVariable),
    Enumeration(RawVariable),
    Clock(RawVariable),
}

impl RawVariableElement {
    fn split(self) -> (ValueType, RawVariable) {
        match self {
            RawVariableElement::Float32(v) => (ValueType::Float32, v),
            RawVariableElement::Float64(v) => (ValueType::Float64, v),
            RawVariableElement::Int8(v) => (ValueType::Int8, v),
            RawVariableElement::UInt8(v) => (ValueType::UInt8, v),
            RawVariableElement::Int16(v) => (ValueType::Int16, v),
            RawVariableElement::UInt16(v) => (ValueType::UInt16, v),
            RawVariableElement::Int32(v) => (ValueType::Int32, v),
            RawVariableElement::UInt32(v) => (ValueType::UInt32, v),
            RawVariableElement::Int64(v) => (ValueType::Int64, v),
            RawVariableElement::UInt64(v) => (ValueType::UInt64, v),
            RawVariableElement::Boolean(v) => (ValueType::Boolean, v),
            RawVariableElement::String(v) => (ValueType::String, v),
            RawVariableElement::Binary(v) => (ValueType::Binary, v),
            RawVariableElement::Enumeration(v) => (ValueType::Enumeration, v),
            RawVariableElement::Clock(v) => (ValueType::Clock, v),
        }
    }
}

#[derive(Debug, Deserialize)]
struct RawVariable {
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
    #[serde(rename = "@mimeType")]
    mime_type: Option<String>,
    #[serde(rename = "@maxSize")]
    max_size: Option<String>,
    #[serde(rename = "Dimension", default)]
    dimensions: Vec<RawDimension>,
    #[serde(rename = "Start", default)]
    starts: Vec<RawStart>,
    #[serde(rename = "Alias", default)]
    aliases: Vec<RawAlias>,
}

#[derive(Debug, Deserialize)]
struct RawDimension {
    #[serde(rename = "@start")]
    start: Option<String>,
    #[serde(rename = "@valueReference")]
    value_reference: Option<String>,
}

#[derive(Debug, Deserialize)]
struct RawStart {
    #[serde(rename = "@value")]
    value: Option<String>,
}

#[derive(Debug, Deserialize)]
struct RawAlias {
    #[serde(rename = "@name")]
    name: Option<String>,
    #[serde(rename = "@description")]
    description: Option<String>,
    #[serde(rename = "@displayUnit")]
    display_unit: Option<String>,
}

#[derive(Debug, Default, Deserialize)]
struct RawModelStructure {
    #[serde(rename = "$value", default)]
    entries: Vec<RawStructureElement>,
}

#[derive(Debug, Deserialize)]
enum RawStructureElement {
    Output(RawUnknown),
    ContinuousStateDerivative(RawUnknown),
    ClockedState(serde::de::IgnoredAny),
    InitialUnknown(RawUnknown),
    EventIndicator(RawUnknown),
}

#[derive(Debug, Deserialize)]
struct RawUnknown {
    #[serde(rename = "@valueReference")]
    value_reference: Option<String>,
    #[serde(rename = "@dependencies")]
    dependencies: Option<String>,
    #[serde(rename = "@dependenciesKind")]
    dependencies_kind: Option<String>,
}

fn parts(raw: RawModelDescription) -> Result<Parts, DescriptionError> {
    let root = Attrs { element: "fmiModelDescription" };
    let fmi_version = root.required("fmiVersion", raw.fmi_version)?;
    let model_name = root.required("modelName", raw.model_name)?;
    let token = root.required("instantiationToken", raw.instantiation_token)?;
    if raw.co_simulation.is_none() && raw.model_exchange.is_none() {
        return Err(DescriptionError::NoInterface { scheduled_execution: raw.scheduled_execution.is_some() });
    }
    let co_simulation = raw.co_simulation.map(validate_co_simulation).transpose()?;
    let model_exchange = raw.model_exchange.map(validate_model_exchange).transpose()?;
    let unit_definitions = validate_each(raw.unit_definitions.map(|u| u.units), validate_unit)?;
    let type_definitions = validate_each(raw.type_definitions.map(|t| t.types), validate_type_definition)?;
    let log_categories = validate_log_categories(raw.log_categories)?;
    let default_experiment = validate_default_experiment(raw.default_experiment)?;

    let raw_variables =
        raw.model_variables.ok_or(DescriptionError::MissingElement { element: "ModelVariables" })?.variables;
    let mut variables = Vec::with_capacity(raw_variables.len());
    let mut pending = Vec::with_capacity(raw_variables.len());
    for (i, element) in raw_variables.into_iter().enumerate() {
        let (value_type, rv) = element.split();
        let (v, references) = validate_variable(i, value_type, rv, &type_definitions)?;
        variables.push(v);
        pending.push(references);
    }
    // Value references -> indices (a repeated one is refused by `assemble`).
    let mut index_of: HashMap<u32, usize> = HashMap::with_capacity(variables.len());
    for (i, v) in variables.iter().enumerate() {
        index_of.entry(v.value_reference).or_insert(i);
    }
    for (i, references) in pending.into_iter().enumerate() {
        resolve(&mut variables, i, references, &index_of)?;
    }
    for v in &variables {
        check_start_count(v, &variables)?;
    }

    let raw_structure = raw.model_structure.ok_or(DescriptionError::MissingElement { element: "ModelStructure" })?;
    let mut model_structure = ModelStructure::default();
    for entry in raw_structure.entries {
        let (section, list, u) = match entry {
            RawStructureElement::Output(u) => ("Output", &mut model_structure.outputs, u),
            RawStructureElement::ContinuousStateDerivative(u) => {
                ("ContinuousStateDerivative", &mut model_structure.derivatives, u)
            }
            RawStructureElement::InitialUnknown(u) => ("InitialUnknown", &mut model_structure.initial_unknowns, u),
            RawStructureElement::EventIndicator(u) => ("EventIndicator", &mut model_structure.event_indicators, u),
            // Clocked states belong to Scheduled Execution and event mode.
            RawStructureElement::ClockedState(_) => continue,
        };
        list.push(validate_unknown(section, u, &index_of)?);
    }
    Ok(Parts {
        fmi: FmiVersion::Fmi3,
        fmi_version,
        model_name,
        token,
        description: raw.description,
        author: raw.author,
        version: raw.version,
        generation_tool: raw.generation_tool,
        generation_date_and_time: raw.generation_date_and_time,
        co_simulation,
        model_exchange,
        number_of_event_indicators: None,
        unit_definitions,
        type_definitions,
        log_categories,
        default_experiment,
        variables,
        model_structure,
    })
}

fn validate_co_simulation(cs: RawInterface) -> Result<CoSimulation, DescriptionError> {
    let a = Attrs { element: "CoSimulation" };
    Ok(CoSimulation {
        model_identifier: model_identifier("CoSimulation", cs.model_identifier)?,
        needs_execution_tool: a.flag("needsExecutionTool", &cs.needs_execution_tool)?,
        can_handle_variable_communication_step_size: a
            .flag("canHandleVariableCommunicationStepSize", &cs.can_handle_variable_communication_step_size)?,
        max_output_derivative_order: a.u32("maxOutputDerivativeOrder", &cs.max_output_derivative_order)?.unwrap_or(0),
        can_be_instantiated_only_once_per_process: a
            .flag("canBeInstantiatedOnlyOncePerProcess", &cs.can_be_instantiated_only_once_per_process)?,
        can_get_and_set_fmu_state: a.flag("canGetAndSetFMUState", &cs.can_get_and_set_fmu_state)?,
        can_serialize_fmu_state: a.flag("canSerializeFMUState", &cs.can_serialize_fmu_state)?,
        provides_directional_derivative: a
            .flag("providesDirectionalDerivatives", &cs.provides_directional_derivatives)?,
        provides_adjoint_derivatives: a.flag("providesAdjointDerivatives", &cs.provides_adjoint_derivatives)?,
        provides_per_element_dependencies: a
            .flag("providesPerElementDependencies", &cs.provides_per_element_dependencies)?,
        fixed_internal_step_size: a.f64("fixedInternalStepSize", &cs.fixed_internal_step_size)?,
        recommended_intermediate_input_smoothness: a
            .i32("recommendedIntermediateInputSmoothness", &cs.recommended_intermediate_input_smoothness)?
            .unwrap_or(0),
        provides_intermediate_update: a.flag("providesIntermediateUpdate", &cs.provides_intermediate_update)?,
        might_return_early_from_do_step: a.flag("mightReturnEarlyFromDoStep", &cs.might_return_early_from_do_step)?,
        can_return_early_after_intermediate_update: a
            .flag("canReturnEarlyAfterIntermediateUpdate", &cs.can_return_early_after_intermediate_update)?,
        has_event_mode: a.flag("hasEventMode", &cs.has_event_mode)?,
        provides_evaluate_discrete_states: a
            .flag("providesEvaluateDiscreteStates", &cs.provides_evaluate_discrete_states)?,
        ..CoSimulation::default()
    })
}

fn validate_model_exchange(me: RawInterface) -> Result<ModelExchange, DescriptionError> {
    let a = Attrs { element: "ModelExchange" };
    Ok(ModelExchange {
        model_identifier: model_identifier("ModelExchange", me.model_identifier)?,
        needs_execution_tool: a.flag("needsExecutionTool", &me.needs_execution_tool)?,
        needs_completed_integrator_step: a.flag("needsCompletedIntegratorStep", &me.needs_completed_integrator_step)?,
        can_be_instantiated_only_once_per_process: a
            .flag("canBeInstantiatedOnlyOncePerProcess", &me.can_be_instantiated_only_once_per_process)?,
        can_get_and_set_fmu_state: a.flag("canGetAndSetFMUState", &me.can_get_and_set_fmu_state)?,
        can_serialize_fmu_state: a.flag("canSerializeFMUState", &me.can_serialize_fmu_state)?,
        provides_directional_derivative: a
            .flag("providesDirectionalDerivatives", &me.provides_directional_derivatives)?,
        provides_adjoint_derivatives: a.flag("providesAdjointDerivatives", &me.provides_adjoint_derivatives)?,
        provides_per_element_dependencies: a
            .flag("providesPerElementDependencies", &me.provides_per_element_dependencies)?,
        provides_evaluate_discrete_states: a
            .flag("providesEvaluateDiscreteStates", &me.provides_evaluate_discrete_states)?,
        ..ModelExchange::default()
    })
}

/// The type in which `min`, `max`, `start` and items of `t` are written
/// (an Enumeration's as Int64).
fn written_as(t: ValueType) -> ValueType {
    if t == ValueType::Enumeration {
        ValueType::Int64
    } else {
        t
    }
}

fn validate_type_definition(i: usize, element: RawTypeElement) -> Result<SimpleType, DescriptionError> {
    let (value_type, t) = match element {
        RawTypeElement::Float32Type(t) => (ValueType::Float32, t),
        RawTypeElement::Float64Type(t) => (ValueType::Float64, t),
        RawTypeElement::Int8Type(t) => (ValueType::Int8, t),
        RawTypeElement::UInt8Type(t) => (ValueType::UInt8, t),
        RawTypeElement::Int16Type(t) => (ValueType::Int16, t),
        RawTypeElement::UInt16Type(t) => (ValueType::UInt16, t),
        RawTypeElement::Int32Type(t) => (ValueType::Int32, t),
        RawTypeElement::UInt32Type(t) => (ValueType::UInt32, t),
        RawTypeElement::Int64Type(t) => (ValueType::Int64, t),
        RawTypeElement::UInt64Type(t) => (ValueType::UInt64, t),
        RawTypeElement::BooleanType(t) => (ValueType::Boolean, t),
        RawTypeElement::StringType(t) => (ValueType::String, t),
        RawTypeElement::BinaryType(t) => (ValueType::Binary, t),
        RawTypeElement::EnumerationType(t) => (ValueType::Enumeration, t),
        RawTypeElement::ClockType(t) => (ValueType::Clock, t),
    };
    let (name, element) = named(&format!("{}Type", value_type.name()), i, t.name)?;
    let quoted = element.clone();
    let v = VarAttrs { variable: &quoted };
    let bound = |attribute: &'static str, text: &Option<String>| {
        if value_type.is_numeric() {
            v.value(attribute, text, written_as(value_type), value_type.name())
        } else {
            Ok(None)
        }
    };
    let items = t
        .items
        .into_iter()
        .map(|item| {
            let a = Attrs { element: &element };
            let item_name = a.required("Item name", item.name)?;
            let text = item.value.ok_or_else(|| DescriptionError::MissingAttribute {
                element: format!("{element} Item \"{item_name}\""),
                attribute: "value",
            })?;
            let value = i64::from_str(text.trim()).map_err(|_| DescriptionError::InvalidAttribute {
                element: format!("{element} Item \"{item_name}\""),
                attribute: "value",
                value: text.clone(),
                expected: "a 64-bit integer",
            })?;
            Ok((item_name, value, item.description))
        })
        .collect::<Result<Vec<_>, DescriptionError>>()?;
    Ok(SimpleType {
        name,
        description: t.description,
        value_type,
        quantity: t.quantity,
        unit: t.unit,
        display_unit: t.display_unit,
        min: bound("min", &t.min)?,
        max: bound("max", &t.max)?,
        nominal: if value_type.is_float() { v.f64("nominal", &t.nominal)? } else { None },
        items,
    })
}

/// Value references a variable names, resolved once every variable is read.
struct References {
    derivative: Option<u32>,
    dimensions: Vec<Result<u64, u32>>,
}

fn validate_variable(
    i: usize,
    value_type: ValueType,
    rv: RawVariable,
    types: &[SimpleType],
) -> Result<(Variable, References), DescriptionError> {
    let raw_header = RawHeader {
        name: rv.name,
        value_reference: rv.value_reference,
        causality: rv.causality,
        variability: rv.variability,
        initial: rv.initial,
    };
    let header = Header::validate(i, raw_header, true)?;
    let a = header.attrs();
    let variability = header.variability.unwrap_or(match header.causality {
        // The standard requires fixed or tunable there; an FMU that leaves
        // it out gets the stricter one.
        Causality::Parameter | Causality::CalculatedParameter | Causality::StructuralParameter => Variability::Fixed,
        _ if value_type.is_float() => Variability::Continuous,
        _ => Variability::Discrete,
    });
    let declared = header.declared(types, &rv.declared_type, value_type, value_type.name())?;
    let written = written_as(value_type);
    let bound = |attribute: &'static str, text: &Option<String>| {
        if value_type.is_numeric() {
            a.value(attribute, text, written, value_type.name())
        } else {
            Ok(None)
        }
    };
    let start = match value_type {
        ValueType::String | ValueType::Binary => {
            if rv.starts.is_empty() {
                None
            } else {
                let values = rv
                    .starts
                    .iter()
                    .map(|s| {
                        let text = s.value.clone().unwrap_or_default();
                        Value::parse(value_type, &text)
                            .ok_or_else(|| a.invalid("Start value", &text, "hexadecimal bytes"))
                    })
                    .collect::<Result<Vec<_>, _>>()?;
                Some(values)
            }
        }
        ValueType::Clock => None,
        _ => a.values("start", &rv.start, written, value_type.name())?,
    };
    let derivative = a.get("derivative", &rv.derivative, "a value reference", parse_u32)?;
    let mut dimensions = Vec::with_capacity(rv.dimensions.len());
    for d in &rv.dimensions {
        let bad = |problem: String| DescriptionError::Dimension { variable: header.name.clone(), problem };
        dimensions.push(match (&d.start, &d.value_reference) {
            (Some(s), None) => Ok(parse_u64(s).ok_or_else(|| bad(format!("start=\"{s}\" is not a size")))?),
            (None, Some(r)) => {
                Err(parse_u32(r).ok_or_else(|| bad(format!("valueReference=\"{r}\" is not a value reference")))?)
            }
            _ => return Err(bad("must have exactly one of start and valueReference".into())),
        });
    }
    let mut v = header.variable(value_type, variability, rv.description);
    if value_type.is_float() {
        float_attributes(&mut v, &a, declared, rv.unit, rv.display_unit, &rv.nominal, &rv.reinit)?;
    }
    inherit_common(&mut v, declared, bound("min", &rv.min)?, bound("max", &rv.max)?, rv.quantity);
    v.declared_type = rv.declared_type;
    v.start = start;
    if value_type == ValueType::Binary {
        v.mime_type = rv.mime_type;
        v.max_size = a.get("maxSize", &rv.max_size, "a size in bytes", parse_u64)?;
    }
    v.aliases = rv
        .aliases
        .into_iter()
        .map(|al| {
            let alias_name = al.name.ok_or_else(|| DescriptionError::VariableMissingAttribute {
                variable: format!("{} <Alias>", header.quoted),
                attribute: "name",
            })?;
            Ok(Alias { name: alias_name, description: al.description, display_unit: al.display_unit })
        })
        .collect::<Result<Vec<_>, DescriptionError>>()?;
    Ok((v, References { derivative, dimensions }))
}

/// Resolves the `derivative` and `<Dimension>` value references of variable `i`.
fn resolve(
    variables: &mut [Variable],
    i: usize,
    references: References,
    index_of: &HashMap<u32, usize>,
) -> Result<(), DescriptionError> {
    let name = variables[i].name.clone();
    if let Some(vr) = references.derivative {
        let state = *index_of.get(&vr).ok_or_else(|| DescriptionError::UnknownValueReference {
            context: format!("variable \"{name}\" attribute derivative"),
            value_reference: vr,
        })?;
        variables[i].derivative = Some(state);
    }
    let mut dimensions = Vec::with_capacity(references.dimensions.len());
    for d in references.dimensions {
        dimensions.push(match d {
            Ok(n) => Dimension::Fixed(n),
            Err(vr) => {
                let p = *index_of.get(&vr).ok_or_else(|| DescriptionError::UnknownValueReference {
                    context: format!("variable \"{name}\" <Dimension>"),
                    value_reference: vr,
                })?;
                let size = &variables[p];
                if !size.value_type.is_integer() || size.is_array() {
                    return Err(DescriptionError::Dimension {
                        variable: name,
                        problem: format!(
                            "valueReference={vr} names \"{}\", a {}{}, not an integer structural parameter",
                            size.name,
                            size.value_type,
                            if size.is_array() { " array" } else { "" }
                        ),
                    });
                }
                Dimension::Variable(p)
            }
        });
    }
    variables[i].dimensions = dimensions;
    Ok(())
}

/// An array's `start` lists one value (for every element) or one per
/// element at the start sizes of its dimensions; any other count is an
/// array that does not match its declared size.
fn check_start_count(v: &Variable, variables: &[Variable]) -> Result<(), DescriptionError> {
    let Some(count) = v.start.as_ref().map(Vec::len) else { return Ok(()) };
    if !v.is_array() || count == 1 {
        return Ok(());
    }
    let mut size: u64 = 1;
    let mut how = Vec::with_capacity(v.dimensions.len());
    for d in &v.dimensions {
        let n = match *d {
            Dimension::Fixed(n) => {
                how.push(n.to_string());
                n
            }
            Dimension::Variable(p) => {
                let by = &variables[p];
                // A size parameter without a usable start: nothing to compare.
                let Some(n) = by.start_value().and_then(Value::as_i128).and_then(|x| u64::try_from(x).ok()) else {
                    return Ok(());
                };
                how.push(format!("{} = {n}", by.name));
                n
            }
        };
        size = size.saturating_mul(n);
    }
    if count as u64 == size {
        return Ok(());
    }
    Err(DescriptionError::ArraySize {
        variable: v.name.clone(),
        problem: format!(
            "start lists {count} values, but the array has {size} element(s) ({}): give one value per element, or one for all",
            how.join(" x ")
        ),
    })
}

fn validate_unknown(
    section: &'static str,
    u: RawUnknown,
    index_of: &HashMap<u32, usize>,
) -> Result<Unknown, DescriptionError> {
    let element = format!("ModelStructure/{section}");
    let a = Attrs { element: &element };
    let text = a.required("valueReference", u.value_reference)?;
    let vr = parse_u32(&text).ok_or_else(|| DescriptionError::InvalidAttribute {
        element: element.clone(),
        attribute: "valueReference",
        value: text.clone(),
        expected: "a value reference",
    })?;
    let lookup = |vr: u32| {
        index_of.get(&vr).copied().ok_or_else(|| DescriptionError::UnknownValueReference {
            context: format!("<ModelStructure><{section}>"),
            value_reference: vr,
        })
    };
    let variable = lookup(vr)?;
    let reference = format!("valueReference {vr}");
    let (dependencies, dependencies_kind) =
        dependencies(section, &reference, &u.dependencies, &u.dependencies_kind, |tok| {
            let d = parse_u32(tok).ok_or_else(|| DescriptionError::Dependencies {
                section,
                reference: reference.clone(),
                problem: format!("dependencies entry \"{tok}\" is not a value reference"),
            })?;
            lookup(d).map_err(|_| DescriptionError::Dependencies {
                section,
                reference: reference.clone(),
                problem: format!("depends on value reference {d}, which names no variable"),
            })
        })?;
    Ok(Unknown { variable, dependencies, dependencies_kind })
}
