//! The version-neutral model description: what the master needs to know of
//! an FMU, whichever FMI version declared it. A parser per version
//! (`import::fmi2::description`, `import::fmi3::description`) reads its
//! XML with quick-xml + serde into raw structs (every attribute kept as
//! text) and converts them into the `Parts` of this model; `assemble`
//! then runs the checks both versions share and builds the
//! [`ModelDescription`]. The version is read from the root's `fmiVersion`
//! attribute first.
//!
//! Conventions:
//! * variable indices are **0-based** positions in
//!   [`ModelDescription::variables`]; the model structure, derivatives and
//!   dimensions refer to variables by these indices (FMI 2.0 writes 1-based
//!   indices, FMI 3.0 value references; both are converted);
//! * a dependency list of `None` means "not declared: depends on
//!   everything", `Some(vec![])` means "depends on nothing";
//! * FMI 2.0 types are FMI 3.0's: Real is Float64, Integer is Int32; an
//!   Enumeration's values (start, min, max, items) are i64;
//! * a variable's `unit`, `quantity`, `min`, `max` and `nominal` are its
//!   own, or inherited from its `declaredType` when it has none.

mod assemble;
pub(crate) mod attrs;
pub(crate) mod common;
mod error;
pub(crate) mod header;
mod structure;
mod types;
mod variable;

use std::collections::HashMap;
use std::str::FromStr;

pub(crate) use assemble::{assemble, Parts};
pub use error::DescriptionError;
pub use structure::{ContinuousState, ModelStructure, OutputDependency, Unknown};
pub use types::{
    Capabilities, Causality, CoSimulation, DependencyKind, FmiVersion, Initial, Interface, ModelExchange, Variability,
};
pub use variable::{
    Alias, BaseUnit, DefaultExperiment, Dimension, DisplayUnit, LogCategory, SimpleType, Unit, Variable,
};

use crate::value::{Value, ValueType};

/// The FMI 2.0 name of [`Variable`], kept for code written against it.
pub type ScalarVariable = Variable;

/// A validated `modelDescription.xml` of either version.
#[derive(Debug, Clone)]
pub struct ModelDescription {
    pub(crate) fmi: FmiVersion,
    pub(crate) fmi_version: String,
    pub(crate) model_name: String,
    pub(crate) token: String,
    pub(crate) description: Option<String>,
    pub(crate) author: Option<String>,
    pub(crate) version: Option<String>,
    pub(crate) generation_tool: Option<String>,
    pub(crate) generation_date_and_time: Option<String>,
    pub(crate) co_simulation: Option<CoSimulation>,
    pub(crate) model_exchange: Option<ModelExchange>,
    pub(crate) number_of_event_indicators: usize,
    pub(crate) continuous_states: Vec<ContinuousState>,
    pub(crate) unit_definitions: Vec<Unit>,
    pub(crate) type_definitions: Vec<SimpleType>,
    pub(crate) log_categories: Vec<LogCategory>,
    pub(crate) default_experiment: Option<DefaultExperiment>,
    pub(crate) variables: Vec<Variable>,
    pub(crate) model_structure: ModelStructure,
    pub(crate) output_dependencies: Vec<OutputDependency>,
    pub(crate) by_name: HashMap<String, usize>,
    /// (reference space, value reference) -> first variable with it.
    pub(crate) by_reference: HashMap<(u8, u32), usize>,
}

/// The `fmiVersion` of the root element `fmiModelDescription` (checked to
/// be the root: serde does not look at its name).
fn root_version(xml: &str) -> Result<Option<String>, DescriptionError> {
    use quick_xml::events::Event;
    let mut reader = quick_xml::Reader::from_str(xml);
    loop {
        match reader.read_event() {
            Ok(Event::Start(e)) | Ok(Event::Empty(e)) => {
                let name = String::from_utf8_lossy(e.name().as_ref()).into_owned();
                if name != "fmiModelDescription" {
                    return Err(DescriptionError::WrongRoot { found: name });
                }
                for attribute in e.attributes().flatten() {
                    if attribute.key.as_ref() == b"fmiVersion" {
                        let value = attribute
                            .unescape_value()
                            .map_err(|e| DescriptionError::Xml(quick_xml::DeError::from(e)))?;
                        return Ok(Some(value.into_owned()));
                    }
                }
                return Ok(None);
            }
            Ok(Event::Eof) => return Err(DescriptionError::WrongRoot { found: "(none: empty document)".into() }),
            Ok(_) => {}
            Err(e) => return Err(DescriptionError::Xml(quick_xml::DeError::from(e))),
        }
    }
}

impl ModelDescription {
    /// Parse and validate the text of a `modelDescription.xml`: FMI 2.0 or
    /// 3.0, told by its `fmiVersion` (`2.0`, or `3.0` with an optional
    /// pre-release suffix such as `3.0-beta.1`).
    pub fn parse(xml: &str) -> Result<ModelDescription, DescriptionError> {
        let version = root_version(xml)?.ok_or_else(|| DescriptionError::MissingAttribute {
            element: "fmiModelDescription".into(),
            attribute: "fmiVersion",
        })?;
        match version.trim() {
            "2.0" => super::fmi2::description::parse(xml),
            v if v == "3.0" || v.starts_with("3.0-") || v.starts_with("3.0.") => super::fmi3::description::parse(xml),
            _ => Err(DescriptionError::UnsupportedVersion { found: version }),
        }
    }

    /// The FMI version.
    pub fn fmi(&self) -> FmiVersion {
        self.fmi
    }
    /// `fmiVersion` as written (`2.0`, `3.0`).
    pub fn fmi_version(&self) -> &str {
        &self.fmi_version
    }
    /// `modelName`.
    pub fn model_name(&self) -> &str {
        &self.model_name
    }
    /// The token the binary checks at instantiation: FMI 2.0 `guid`, FMI
    /// 3.0 `instantiationToken`.
    pub fn guid(&self) -> &str {
        &self.token
    }
    /// The same as [`ModelDescription::guid`], by FMI 3.0's name.
    pub fn instantiation_token(&self) -> &str {
        &self.token
    }
    /// `description`.
    pub fn description(&self) -> Option<&str> {
        self.description.as_deref()
    }
    /// `author`.
    pub fn author(&self) -> Option<&str> {
        self.author.as_deref()
    }
    /// `version` (of the model).
    pub fn version(&self) -> Option<&str> {
        self.version.as_deref()
    }
    /// `generationTool`.
    pub fn generation_tool(&self) -> Option<&str> {
        self.generation_tool.as_deref()
    }
    /// `generationDateAndTime`.
    pub fn generation_date_and_time(&self) -> Option<&str> {
        self.generation_date_and_time.as_deref()
    }
    /// The `<CoSimulation>` capabilities, if the FMU offers Co-Simulation.
    pub fn co_simulation(&self) -> Option<&CoSimulation> {
        self.co_simulation.as_ref()
    }
    /// The `<ModelExchange>` capabilities, if the FMU offers Model Exchange.
    pub fn model_exchange(&self) -> Option<&ModelExchange> {
        self.model_exchange.as_ref()
    }
    /// The interfaces offered, Co-Simulation first.
    pub fn interfaces(&self) -> Vec<Interface> {
        let mut v = Vec::with_capacity(2);
        if self.co_simulation.is_some() {
            v.push(Interface::CoSimulation);
        }
        if self.model_exchange.is_some() {
            v.push(Interface::ModelExchange);
        }
        v
    }
    /// Whether the FMU offers `interface`.
    pub fn offers(&self, interface: Interface) -> bool {
        self.model_identifier(interface).is_some()
    }
    /// The interface a master uses unless told otherwise: Co-Simulation if
    /// offered, else Model Exchange.
    pub fn default_interface(&self) -> Interface {
        if self.co_simulation.is_some() {
            Interface::CoSimulation
        } else {
            Interface::ModelExchange
        }
    }
    /// `modelIdentifier` of `interface`, if offered.
    pub fn model_identifier(&self, interface: Interface) -> Option<&str> {
        match interface {
            Interface::CoSimulation => self.co_simulation.as_ref().map(|c| c.model_identifier.as_str()),
            Interface::ModelExchange => self.model_exchange.as_ref().map(|m| m.model_identifier.as_str()),
        }
    }
    /// The capability flags of `interface`, if offered.
    pub fn capabilities(&self, interface: Interface) -> Option<Capabilities> {
        match interface {
            Interface::CoSimulation => self.co_simulation.as_ref().map(|c| Capabilities {
                can_be_instantiated_only_once_per_process: c.can_be_instantiated_only_once_per_process,
                can_get_and_set_fmu_state: c.can_get_and_set_fmu_state,
                can_serialize_fmu_state: c.can_serialize_fmu_state,
                provides_directional_derivative: c.provides_directional_derivative,
            }),
            Interface::ModelExchange => self.model_exchange.as_ref().map(|m| Capabilities {
                can_be_instantiated_only_once_per_process: m.can_be_instantiated_only_once_per_process,
                can_get_and_set_fmu_state: m.can_get_and_set_fmu_state,
                can_serialize_fmu_state: m.can_serialize_fmu_state,
                provides_directional_derivative: m.provides_directional_derivative,
            }),
        }
    }
    /// The number of event indicators: FMI 2.0 `numberOfEventIndicators`
    /// (0 if not given); FMI 3.0 the elements of the `<EventIndicator>`
    /// variables at their default sizes (an FMI 3.0 instance tells its own
    /// after configuration: `fmi3GetNumberOfEventIndicators`).
    pub fn number_of_event_indicators(&self) -> usize {
        self.number_of_event_indicators
    }
    /// The continuous states with their derivatives, in state-vector order.
    pub fn continuous_states(&self) -> &[ContinuousState] {
        &self.continuous_states
    }
    /// The length of the state vector at the default sizes (array states
    /// count every element).
    pub fn number_of_continuous_states(&self) -> usize {
        self.continuous_states.iter().map(|s| self.default_size(s.state).unwrap_or(1)).sum::<u64>() as usize
    }
    /// `<UnitDefinitions>`.
    pub fn unit_definitions(&self) -> &[Unit] {
        &self.unit_definitions
    }
    /// A unit definition by name.
    pub fn unit(&self, name: &str) -> Option<&Unit> {
        self.unit_definitions.iter().find(|u| u.name == name)
    }
    /// `<TypeDefinitions>`.
    pub fn type_definitions(&self) -> &[SimpleType] {
        &self.type_definitions
    }
    /// The type definition `name`.
    pub fn type_definition(&self, name: &str) -> Option<&SimpleType> {
        self.type_definitions.iter().find(|t| t.name == name)
    }
    /// `<LogCategories>`.
    pub fn log_categories(&self) -> &[LogCategory] {
        &self.log_categories
    }
    /// `<DefaultExperiment>`, if present.
    pub fn default_experiment(&self) -> Option<&DefaultExperiment> {
        self.default_experiment.as_ref()
    }
    /// All variables, in XML order (index = 0-based variable index).
    pub fn variables(&self) -> &[Variable] {
        &self.variables
    }
    /// A variable by 0-based index.
    pub fn variable_at(&self, index: usize) -> Option<&Variable> {
        self.variables.get(index)
    }
    /// 0-based index of the variable with this name.
    pub fn variable_index(&self, name: &str) -> Option<usize> {
        self.by_name.get(name).copied()
    }
    /// The variable with this name.
    pub fn variable(&self, name: &str) -> Option<&Variable> {
        self.variable_index(name).and_then(|i| self.variables.get(i))
    }
    /// The (first) variable with this value reference: FMI 3.0 value
    /// references are unique, FMI 2.0 ones per base type (`value_type`;
    /// Integer and Enumeration share one space).
    pub fn variable_by_reference(&self, value_type: ValueType, value_reference: u32) -> Option<&Variable> {
        self.by_reference
            .get(&(reference_space(self.fmi, value_type), value_reference))
            .and_then(|&i| self.variables.get(i))
    }
    /// 0-based index of the variable with this value reference (FMI 3.0).
    pub fn index_by_reference(&self, value_type: ValueType, value_reference: u32) -> Option<usize> {
        self.by_reference.get(&(reference_space(self.fmi, value_type), value_reference)).copied()
    }

    /// The size of each dimension of variable `index` (empty for a
    /// scalar), a dimension that names a variable taking `size_of(that
    /// variable's index)` if given, else that variable's start value.
    pub fn extents(&self, index: usize, size_of: &dyn Fn(usize) -> Option<u64>) -> Result<Vec<u64>, String> {
        let Some(v) = self.variables.get(index) else { return Err(format!("no variable #{}", index + 1)) };
        v.dimensions
            .iter()
            .map(|d| match *d {
                Dimension::Fixed(n) => Ok(n),
                Dimension::Variable(p) => size_of(p).map_or_else(|| self.start_size(p), Ok),
            })
            .collect()
    }

    /// The start value of size variable `p` as a size.
    fn start_size(&self, p: usize) -> Result<u64, String> {
        let Some(v) = self.variables.get(p) else { return Err(format!("no variable #{}", p + 1)) };
        match v.start_value().and_then(Value::as_i128) {
            Some(x) if x >= 0 => u64::try_from(x).map_err(|e| e.to_string()),
            Some(x) => Err(format!("{} = {x} is not a size", v.name)),
            None => Err(format!("{} has no start value to size an array with", v.name)),
        }
    }

    /// The number of elements of variable `index` at its default sizes (1
    /// for a scalar); `None` if a size cannot be told.
    pub fn default_size(&self, index: usize) -> Option<u64> {
        self.extents(index, &|_| None).ok().map(|e| e.iter().product())
    }

    /// Replace FMI 2.0 value-reference placeholders in a logged message
    /// (`#r12#` -> the name of Real variable 12; `i`, `b`, `s` for Integer,
    /// Boolean, String; `##` -> `#`). Unknown placeholders are left as they
    /// are, and FMI 3.0 messages are left alone (it has no placeholders).
    pub fn expand_value_references(&self, message: &str) -> String {
        if self.fmi != FmiVersion::Fmi2 || !message.contains('#') {
            return message.to_string();
        }
        let mut out = String::with_capacity(message.len());
        let mut rest = message;
        while let Some(pos) = rest.find('#') {
            out.push_str(&rest[..pos]);
            let after = &rest[pos + 1..];
            if let Some(tail) = after.strip_prefix('#') {
                out.push('#');
                rest = tail;
                continue;
            }
            let value_type = match after.as_bytes().first() {
                Some(b'r') => Some(ValueType::Float64),
                Some(b'i') => Some(ValueType::Int32),
                Some(b'b') => Some(ValueType::Boolean),
                Some(b's') => Some(ValueType::String),
                _ => None,
            };
            let replaced = value_type.and_then(|t| {
                let end = after.find('#')?;
                let vr = u32::from_str(&after[1..end]).ok()?;
                let v = self.variable_by_reference(t, vr)?;
                Some((v.name.as_str(), end))
            });
            match replaced {
                Some((name, end)) => {
                    out.push_str(name);
                    rest = &after[end + 1..];
                }
                None => {
                    out.push('#');
                    rest = after;
                }
            }
        }
        out.push_str(rest);
        out
    }

    /// Variables with the given causality, with their 0-based index.
    pub fn variables_with(&self, causality: Causality) -> impl Iterator<Item = (usize, &Variable)> + '_ {
        self.variables.iter().enumerate().filter(move |(_, v)| v.causality == causality)
    }
    /// Inputs, with their 0-based index.
    pub fn inputs(&self) -> impl Iterator<Item = (usize, &Variable)> + '_ {
        self.variables_with(Causality::Input)
    }
    /// Outputs, with their 0-based index.
    pub fn outputs(&self) -> impl Iterator<Item = (usize, &Variable)> + '_ {
        self.variables_with(Causality::Output)
    }
    /// `<ModelStructure>` (0-based indices).
    pub fn model_structure(&self) -> &ModelStructure {
        &self.model_structure
    }
    /// For each output (in model-structure order), the inputs it depends on
    /// directly.
    pub fn output_dependencies(&self) -> &[OutputDependency] {
        &self.output_dependencies
    }
    /// The inputs the output at 0-based `output` index depends on directly:
    /// `None` if `output` is not an output, `Some(None)` if undeclared
    /// (= every input), `Some(Some(list))` otherwise.
    pub fn direct_inputs_of(&self, output: usize) -> Option<Option<&[usize]>> {
        self.output_dependencies.iter().find(|d| d.output == output).map(|d| d.inputs.as_deref())
    }
    /// The name of `t` as this description's version writes it (`Real` in
    /// FMI 2.0, `Float64` in FMI 3.0).
    pub fn type_name(&self, t: ValueType) -> &'static str {
        type_name(self.fmi, t)
    }
}

/// The name of `t` in `version` (FMI 2.0's Real, Integer, ...).
pub(crate) fn type_name(version: FmiVersion, t: ValueType) -> &'static str {
    match version {
        FmiVersion::Fmi2 => t.fmi2_name().unwrap_or_else(|| t.name()),
        FmiVersion::Fmi3 => t.name(),
    }
}

/// The value-reference space of `t`: FMI 3.0 has one, FMI 2.0 one per base
/// type (Integer and Enumeration share one).
pub(crate) fn reference_space(version: FmiVersion, t: ValueType) -> u8 {
    match (version, t) {
        (FmiVersion::Fmi3, _) => 0,
        (FmiVersion::Fmi2, ValueType::Float64) => 1,
        (FmiVersion::Fmi2, ValueType::Int32 | ValueType::Enumeration) => 2,
        (FmiVersion::Fmi2, ValueType::Boolean) => 3,
        (FmiVersion::Fmi2, _) => 4,
    }
}
