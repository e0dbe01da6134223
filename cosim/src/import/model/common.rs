//! The elements both versions write alike (units, log categories, the
//! default experiment, a model identifier, dependency kinds): one serde
//! struct and one validation each, used by both parsers.

use std::str::FromStr;

use serde::Deserialize;

use super::attrs::Attrs;
use super::{BaseUnit, DefaultExperiment, DependencyKind, DescriptionError, DisplayUnit, LogCategory, Unit};

#[derive(Debug, Deserialize)]
pub(crate) struct RawUnitDefinitions {
    #[serde(rename = "Unit", default)]
    pub(crate) units: Vec<RawUnit>,
}

#[derive(Debug, Deserialize)]
pub(crate) struct RawUnit {
    #[serde(rename = "@name")]
    name: Option<String>,
    #[serde(rename = "BaseUnit")]
    base_unit: Option<RawBaseUnit>,
    #[serde(rename = "DisplayUnit", default)]
    display_units: Vec<RawDisplayUnit>,
}

#[derive(Debug, Deserialize)]
struct RawBaseUnit {
    #[serde(rename = "@kg")]
    kg: Option<String>,
    #[serde(rename = "@m")]
    m: Option<String>,
    #[serde(rename = "@s")]
    s: Option<String>,
    #[serde(rename = "@A")]
    a: Option<String>,
    #[serde(rename = "@K")]
    k: Option<String>,
    #[serde(rename = "@mol")]
    mol: Option<String>,
    #[serde(rename = "@cd")]
    cd: Option<String>,
    #[serde(rename = "@rad")]
    rad: Option<String>,
    #[serde(rename = "@factor")]
    factor: Option<String>,
    #[serde(rename = "@offset")]
    offset: Option<String>,
}

#[derive(Debug, Deserialize)]
struct RawDisplayUnit {
    #[serde(rename = "@name")]
    name: Option<String>,
    #[serde(rename = "@factor")]
    factor: Option<String>,
    #[serde(rename = "@offset")]
    offset: Option<String>,
    #[serde(rename = "@inverse")]
    inverse: Option<String>,
}

/// An `<Item>` of an enumeration type.
#[derive(Debug, Deserialize)]
pub(crate) struct RawItem {
    #[serde(rename = "@name")]
    pub(crate) name: Option<String>,
    #[serde(rename = "@value")]
    pub(crate) value: Option<String>,
    #[serde(rename = "@description")]
    pub(crate) description: Option<String>,
}

#[derive(Debug, Deserialize)]
pub(crate) struct RawLogCategories {
    #[serde(rename = "Category", default)]
    pub(crate) categories: Vec<RawCategory>,
}

#[derive(Debug, Deserialize)]
pub(crate) struct RawCategory {
    #[serde(rename = "@name")]
    name: Option<String>,
    #[serde(rename = "@description")]
    description: Option<String>,
}

#[derive(Debug, Deserialize)]
pub(crate) struct RawDefaultExperiment {
    #[serde(rename = "@startTime")]
    start_time: Option<String>,
    #[serde(rename = "@stopTime")]
    stop_time: Option<String>,
    #[serde(rename = "@tolerance")]
    tolerance: Option<String>,
    #[serde(rename = "@stepSize")]
    step_size: Option<String>,
}

/// Validates every element of an optional list (an absent list is empty),
/// giving the validator the element's 0-based index for its messages.
pub(crate) fn validate_each<T, U>(
    list: Option<Vec<T>>,
    validate: impl Fn(usize, T) -> Result<U, DescriptionError>,
) -> Result<Vec<U>, DescriptionError> {
    list.unwrap_or_default().into_iter().enumerate().map(|(i, x)| validate(i, x)).collect()
}

/// The required `name` of the `i`-th (0-based) element `kind` of a list,
/// and the element as messages name it from then on (`Unit "m/s"`).
pub(crate) fn named(kind: &str, i: usize, name: Option<String>) -> Result<(String, String), DescriptionError> {
    let element = format!("{kind} #{}", i + 1);
    let name = Attrs { element: &element }.required("name", name)?;
    let element = format!("{kind} \"{name}\"");
    Ok((name, element))
}

pub(crate) fn validate_unit(i: usize, u: RawUnit) -> Result<Unit, DescriptionError> {
    let (name, element) = named("Unit", i, u.name)?;
    let a = Attrs { element: &element };
    let base_unit = match u.base_unit {
        None => None,
        Some(b) => Some(BaseUnit {
            kg: a.i32("kg", &b.kg)?.unwrap_or(0),
            m: a.i32("m", &b.m)?.unwrap_or(0),
            s: a.i32("s", &b.s)?.unwrap_or(0),
            a: a.i32("A", &b.a)?.unwrap_or(0),
            k: a.i32("K", &b.k)?.unwrap_or(0),
            mol: a.i32("mol", &b.mol)?.unwrap_or(0),
            cd: a.i32("cd", &b.cd)?.unwrap_or(0),
            rad: a.i32("rad", &b.rad)?.unwrap_or(0),
            factor: a.f64("factor", &b.factor)?.unwrap_or(1.0),
            offset: a.f64("offset", &b.offset)?.unwrap_or(0.0),
        }),
    };
    let display_units = u
        .display_units
        .into_iter()
        .map(|d| {
            Ok(DisplayUnit {
                name: a.required("DisplayUnit name", d.name)?,
                factor: a.f64("factor", &d.factor)?.unwrap_or(1.0),
                offset: a.f64("offset", &d.offset)?.unwrap_or(0.0),
                inverse: a.flag("inverse", &d.inverse)?,
            })
        })
        .collect::<Result<Vec<_>, DescriptionError>>()?;
    Ok(Unit { name, base_unit, display_units })
}

pub(crate) fn validate_log_categories(raw: Option<RawLogCategories>) -> Result<Vec<LogCategory>, DescriptionError> {
    validate_each(raw.map(|c| c.categories), |i, c| {
        let element = format!("Category #{}", i + 1);
        let a = Attrs { element: &element };
        Ok(LogCategory { name: a.required("name", c.name)?, description: c.description })
    })
}

pub(crate) fn validate_default_experiment(
    raw: Option<RawDefaultExperiment>,
) -> Result<Option<DefaultExperiment>, DescriptionError> {
    let Some(d) = raw else { return Ok(None) };
    let a = Attrs { element: "DefaultExperiment" };
    Ok(Some(DefaultExperiment {
        start_time: a.f64("startTime", &d.start_time)?,
        stop_time: a.f64("stopTime", &d.stop_time)?,
        tolerance: a.f64("tolerance", &d.tolerance)?,
        step_size: a.f64("stepSize", &d.step_size)?,
    }))
}

/// `modelIdentifier` of `element`: required, and a plain file name.
pub(crate) fn model_identifier(element: &'static str, value: Option<String>) -> Result<String, DescriptionError> {
    let a = Attrs { element };
    let model_identifier = a.required("modelIdentifier", value)?;
    if model_identifier.is_empty()
        || model_identifier.contains(['/', '\\', '\0'])
        || model_identifier == "."
        || model_identifier == ".."
    {
        return Err(DescriptionError::InvalidAttribute {
            element: element.into(),
            attribute: "modelIdentifier",
            value: model_identifier,
            expected: "a file name (no path separators)",
        });
    }
    Ok(model_identifier)
}

/// An entry's `dependencies` (variable indices; `None`: not declared) and
/// `dependenciesKind`.
pub(crate) type Dependencies = (Option<Vec<usize>>, Option<Vec<DependencyKind>>);

/// The `dependencies` (each entry read by `entry` into a variable index)
/// and `dependenciesKind` lists of the entry `reference` in `section`.
pub(crate) fn dependencies(
    section: &'static str,
    reference: &str,
    dependencies: &Option<String>,
    kinds: &Option<String>,
    entry: impl Fn(&str) -> Result<usize, DescriptionError>,
) -> Result<Dependencies, DescriptionError> {
    let dependencies = dependencies
        .as_ref()
        .map(|text| text.split_whitespace().map(entry).collect::<Result<Vec<_>, _>>())
        .transpose()?;
    let kinds = dependency_kinds(section, reference, dependencies.as_ref().map(Vec::len), kinds)?;
    Ok((dependencies, kinds))
}

/// The `dependenciesKind` list of the entry `reference` in `section`, checked
/// against its number of dependencies.
fn dependency_kinds(
    section: &'static str,
    reference: &str,
    dependencies: Option<usize>,
    text: &Option<String>,
) -> Result<Option<Vec<DependencyKind>>, DescriptionError> {
    let problem = |problem: String| DescriptionError::Dependencies { section, reference: reference.into(), problem };
    let kinds = match text {
        None => None,
        Some(text) => Some(
            text.split_whitespace()
                .map(|tok| {
                    DependencyKind::from_str(tok).map_err(|_| {
                        problem(format!(
                            "dependenciesKind entry \"{tok}\" is not one of dependent, constant, fixed, tunable, discrete"
                        ))
                    })
                })
                .collect::<Result<Vec<_>, _>>()?,
        ),
    };
    match (dependencies, &kinds) {
        (None, Some(_)) => Err(problem("dependenciesKind is given without dependencies".into())),
        (Some(d), Some(k)) if d != k.len() => {
            Err(problem(format!("{d} dependencies but {} dependenciesKind entries", k.len())))
        }
        _ => Ok(kinds),
    }
}
