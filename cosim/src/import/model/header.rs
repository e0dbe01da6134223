//! What every variable declares alike in both versions: its header (name,
//! value reference, causality, variability, initial), its declared type,
//! and the attributes it inherits from that type. Each parser reads its
//! own type elements and calls these, so that both give the same messages.

use std::str::FromStr;

use super::attrs::{parse_bool, parse_u32, VarAttrs};
use super::{Causality, DescriptionError, Initial, SimpleType, Variability, Variable};
use crate::value::{Value, ValueType};

/// The header attributes of a variable, as the raw struct keeps them.
pub(crate) struct RawHeader {
    pub(crate) name: Option<String>,
    pub(crate) value_reference: Option<String>,
    pub(crate) causality: Option<String>,
    pub(crate) variability: Option<String>,
    pub(crate) initial: Option<String>,
}

/// The header of a variable, validated.
pub(crate) struct Header {
    /// The name.
    pub(crate) name: String,
    /// The name in quotes, as messages name the variable.
    pub(crate) quoted: String,
    pub(crate) value_reference: u32,
    /// Own, or `local`.
    pub(crate) causality: Causality,
    /// Own, if given (each version has its default).
    pub(crate) variability: Option<Variability>,
    pub(crate) initial: Option<Initial>,
}

/// The causalities of FMI 2.0, for messages.
const CAUSALITIES: &str = "one of parameter, calculatedParameter, input, output, local, independent";
/// The causalities of FMI 3.0 (`structuralParameter` is new), for messages.
const CAUSALITIES_WITH_STRUCTURAL: &str =
    "one of parameter, calculatedParameter, input, output, local, independent, structuralParameter";

impl Header {
    /// Validates the header of variable `i` (0-based, for messages when it
    /// has no name); `structural_parameter` says whether the version
    /// allows that causality (FMI 3.0).
    pub(crate) fn validate(i: usize, raw: RawHeader, structural_parameter: bool) -> Result<Header, DescriptionError> {
        let name = raw.name.ok_or_else(|| DescriptionError::VariableMissingAttribute {
            variable: format!("#{}", i + 1),
            attribute: "name",
        })?;
        if name.is_empty() {
            return Err(DescriptionError::VariableInvalidAttribute {
                variable: format!("#{}", i + 1),
                attribute: "name",
                value: name,
                expected: "a non-empty name".into(),
            });
        }
        let quoted = format!("\"{name}\"");
        let a = VarAttrs { variable: &quoted };
        let value_reference =
            a.get("valueReference", &raw.value_reference, "an unsigned 32-bit integer", parse_u32)?.ok_or_else(
                || DescriptionError::VariableMissingAttribute { variable: quoted.clone(), attribute: "valueReference" },
            )?;
        let (expected, allowed): (&str, fn(Causality) -> bool) = if structural_parameter {
            (CAUSALITIES_WITH_STRUCTURAL, |_| true)
        } else {
            (CAUSALITIES, |c| c != Causality::StructuralParameter)
        };
        let causality = a
            .get("causality", &raw.causality, expected, |s| Causality::from_str(s).ok().filter(|c| allowed(*c)))?
            .unwrap_or(Causality::Local);
        let variability =
            a.get("variability", &raw.variability, "one of constant, fixed, tunable, discrete, continuous", |s| {
                Variability::from_str(s).ok()
            })?;
        let initial =
            a.get("initial", &raw.initial, "one of exact, approx, calculated", |s| Initial::from_str(s).ok())?;
        Ok(Header { name, quoted, value_reference, causality, variability, initial })
    }

    /// The attribute reader that names this variable in its messages.
    pub(crate) fn attrs(&self) -> VarAttrs<'_> {
        VarAttrs { variable: &self.quoted }
    }

    /// The variable of type `value_type` with this header, `variability`
    /// (its own or the version's default) and `description`.
    pub(crate) fn variable(
        &self,
        value_type: ValueType,
        variability: Variability,
        description: Option<String>,
    ) -> Variable {
        let mut v = Variable::new(&self.name, self.value_reference, value_type);
        v.description = description;
        v.causality = self.causality;
        v.variability = variability;
        v.initial = self.initial;
        v
    }

    /// The type definition `declared_type` names among `types`, which must
    /// have the variable's base type (`type_name` as its version names it);
    /// an Enumeration must name one.
    pub(crate) fn declared<'t>(
        &self,
        types: &'t [SimpleType],
        declared_type: &Option<String>,
        value_type: ValueType,
        type_name: &'static str,
    ) -> Result<Option<&'t SimpleType>, DescriptionError> {
        let declared = match declared_type {
            None => None,
            Some(dt) => match types.iter().find(|s| &s.name == dt && s.value_type == value_type) {
                Some(s) => Some(s),
                None => {
                    return Err(DescriptionError::UnknownDeclaredType {
                        variable: self.quoted.clone(),
                        declared_type: dt.clone(),
                        type_name,
                    })
                }
            },
        };
        if value_type == ValueType::Enumeration && declared.is_none() {
            return Err(DescriptionError::VariableMissingAttribute {
                variable: self.quoted.clone(),
                attribute: "declaredType",
            });
        }
        Ok(declared)
    }
}

/// A variable's own `min`, `max` (already read) and `quantity`, or else its
/// declared type's.
pub(crate) fn inherit_common(
    v: &mut Variable,
    declared: Option<&SimpleType>,
    min: Option<Value>,
    max: Option<Value>,
    quantity: Option<String>,
) {
    v.min = min.or_else(|| declared.and_then(|d| d.min.clone()));
    v.max = max.or_else(|| declared.and_then(|d| d.max.clone()));
    v.quantity = quantity.or_else(|| declared.and_then(|d| d.quantity.clone()));
}

/// The attributes only a float variable has: `unit`, `displayUnit` and
/// `nominal` (own, or else its declared type's), and `reinit`.
pub(crate) fn float_attributes(
    v: &mut Variable,
    a: &VarAttrs<'_>,
    declared: Option<&SimpleType>,
    unit: Option<String>,
    display_unit: Option<String>,
    nominal: &Option<String>,
    reinit: &Option<String>,
) -> Result<(), DescriptionError> {
    v.unit = unit.or_else(|| declared.and_then(|d| d.unit.clone()));
    v.display_unit = display_unit.or_else(|| declared.and_then(|d| d.display_unit.clone()));
    v.nominal = a.f64("nominal", nominal)?.or_else(|| declared.and_then(|d| d.nominal));
    v.reinit = a.get("reinit", reinit, "a boolean (true/false)", parse_bool)? == Some(true);
    Ok(())
}
