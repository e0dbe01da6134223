//! Why a `modelDescription.xml` was rejected (either version).

use super::types::Causality;
use crate::value::ValueType;

/// Why a `modelDescription.xml` was rejected.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum DescriptionError {
    /// The text is not well-formed XML or does not fit the expected shape.
    #[error("malformed XML: {0}")]
    Xml(#[from] quick_xml::DeError),
    /// The root element is not `fmiModelDescription`.
    #[error("root element is <{found}>, expected <fmiModelDescription>")]
    WrongRoot {
        /// Name of the root element found.
        found: String,
    },
    /// `fmiVersion` is neither 2.0 nor 3.0.
    #[error("fmiVersion is \"{found}\"; only FMI 2.0 and FMI 3.0 are supported")]
    UnsupportedVersion {
        /// The `fmiVersion` attribute.
        found: String,
    },
    /// The FMU declares no interface the master can run.
    #[error("the FMU declares neither <CoSimulation> nor <ModelExchange>: it cannot be run{}",
        if *.scheduled_execution { " (it offers only Scheduled Execution, which ftt does not run)" } else { "" })]
    NoInterface {
        /// FMI 3.0: it declares `<ScheduledExecution>` only.
        scheduled_execution: bool,
    },
    /// A derivative entry of a Model Exchange FMU does not name the
    /// derivative of a continuous float state.
    #[error("<ModelStructure><{section}>: variable \"{variable}\" {problem}")]
    Derivative {
        /// `Derivatives` (FMI 2.0) or `ContinuousStateDerivative` (FMI 3.0).
        section: &'static str,
        /// The variable the entry names.
        variable: String,
        /// What is wrong.
        problem: String,
    },
    /// A required element is missing.
    #[error("required element <{element}> is missing")]
    MissingElement {
        /// The element.
        element: &'static str,
    },
    /// A required attribute of an element other than a variable is missing.
    #[error("<{element}> lacks the required attribute \"{attribute}\"")]
    MissingAttribute {
        /// The element, e.g. `fmiModelDescription` or `Unit #2`.
        element: String,
        /// The attribute.
        attribute: &'static str,
    },
    /// An attribute of an element other than a variable cannot be parsed.
    #[error("<{element}> attribute {attribute}=\"{value}\" is not {expected}")]
    InvalidAttribute {
        /// The element.
        element: String,
        /// The attribute.
        attribute: &'static str,
        /// Its text.
        value: String,
        /// What it should have been.
        expected: &'static str,
    },
    /// A required attribute of a variable is missing.
    #[error("variable {variable} lacks the required attribute \"{attribute}\"")]
    VariableMissingAttribute {
        /// The variable's name (quoted), or `#n` (1-based) when it has none.
        variable: String,
        /// The attribute.
        attribute: &'static str,
    },
    /// An attribute of a variable (or of its type element) cannot be parsed.
    #[error("variable {variable}: attribute {attribute}=\"{value}\" is not {expected}")]
    VariableInvalidAttribute {
        /// The variable's name (quoted).
        variable: String,
        /// The attribute, e.g. `start` or `causality`.
        attribute: &'static str,
        /// Its text.
        value: String,
        /// What it should have been.
        expected: String,
    },
    /// An FMI 2.0 variable has no type element, or more than one.
    #[error("variable {variable} must have exactly one of <Real>, <Integer>, <Boolean>, <String>, <Enumeration> (found {found})")]
    VariableType {
        /// The variable's name (quoted).
        variable: String,
        /// How many type elements it has.
        found: usize,
    },
    /// A variable names a `declaredType` that is not in `TypeDefinitions`
    /// (or is of another base type).
    #[error("variable {variable}: declaredType \"{declared_type}\" is not a {type_name} type in <TypeDefinitions>")]
    UnknownDeclaredType {
        /// The variable's name (quoted).
        variable: String,
        /// The `declaredType`.
        declared_type: String,
        /// The variable's base type, as its version names it (`Real`, `Float64`).
        type_name: &'static str,
    },
    /// Two variables have the same name.
    #[error("variables #{first} and #{second} are both named \"{name}\"")]
    DuplicateName {
        /// The name.
        name: String,
        /// 1-based index of the first.
        first: usize,
        /// 1-based index of the second.
        second: usize,
    },
    /// FMI 2.0: two variables of one base type share a value reference and
    /// cannot be aliases of each other.
    #[error("variables \"{first}\" and \"{second}\" share the {type_name} value reference {value_reference} but cannot be aliases ({reason})")]
    DuplicateValueReference {
        /// Base type (Integer and Enumeration share one space).
        value_type: ValueType,
        /// Its FMI 2.0 name.
        type_name: &'static str,
        /// The value reference.
        value_reference: u32,
        /// Name of the first variable.
        first: String,
        /// Name of the second variable.
        second: String,
        /// Why they cannot be aliases.
        reason: &'static str,
    },
    /// FMI 3.0: two variables share a value reference (FMI 3.0 value
    /// references are unique; an alias is an `<Alias>` element).
    #[error("variables \"{first}\" and \"{second}\" share the value reference {value_reference}: FMI 3.0 value references are unique (another name for the same value is an <Alias> element)")]
    SharedValueReference {
        /// The value reference.
        value_reference: u32,
        /// Name of the first variable.
        first: String,
        /// Name of the second variable.
        second: String,
    },
    /// A value reference (FMI 3.0 model structure, `derivative`, a
    /// dimension) that names no variable.
    #[error("{context}: value reference {value_reference} names no variable")]
    UnknownValueReference {
        /// Where it is written.
        context: String,
        /// The value reference.
        value_reference: u32,
    },
    /// A `<Dimension>` that does not give a size.
    #[error("variable \"{variable}\": <Dimension> {problem}")]
    Dimension {
        /// The array variable.
        variable: String,
        /// What is wrong.
        problem: String,
    },
    /// An array whose `start` list does not match its size.
    #[error("variable \"{variable}\": {problem}")]
    ArraySize {
        /// The array variable.
        variable: String,
        /// What does not match.
        problem: String,
    },
    /// A `ModelStructure` index is not a variable index (FMI 2.0).
    #[error("<ModelStructure><{section}>: index {index} is out of range (there are {count} variables)")]
    StructureIndexOutOfRange {
        /// `Outputs`, `Derivatives` or `InitialUnknowns`.
        section: &'static str,
        /// The 1-based index as written.
        index: u64,
        /// Number of variables.
        count: usize,
    },
    /// A model structure output entry names a variable that is not an output.
    #[error("<ModelStructure><{section}>: {reference} names variable \"{variable}\", whose causality is {causality}, not output")]
    StructureNotOutput {
        /// `Outputs` (FMI 2.0) or `Output` (FMI 3.0).
        section: &'static str,
        /// How the entry names it (`index 3`, `valueReference 5`).
        reference: String,
        /// The variable's name.
        variable: String,
        /// Its causality.
        causality: Causality,
    },
    /// An output variable is missing from the model structure's outputs, or
    /// listed twice.
    #[error(
        "output variable \"{variable}\" is listed {times} times in <ModelStructure><{section}> (must be exactly once)"
    )]
    OutputListing {
        /// `Outputs` or `Output`.
        section: &'static str,
        /// The variable's name.
        variable: String,
        /// How often it is listed.
        times: usize,
    },
    /// A dependency index is out of range (FMI 2.0).
    #[error("<ModelStructure><{section}>: the Unknown with index {index} depends on {dependency}, which is out of range (there are {count} variables)")]
    DependencyOutOfRange {
        /// `Outputs`, `Derivatives` or `InitialUnknowns`.
        section: &'static str,
        /// The Unknown's 1-based index.
        index: u64,
        /// The 1-based dependency as written.
        dependency: u64,
        /// Number of variables.
        count: usize,
    },
    /// `dependencies` / `dependenciesKind` of an entry are malformed.
    #[error("<ModelStructure><{section}>: the entry for {reference}: {problem}")]
    Dependencies {
        /// The section.
        section: &'static str,
        /// How the entry names its variable (`index 3`, `valueReference 5`).
        reference: String,
        /// What is wrong.
        problem: String,
    },
}
