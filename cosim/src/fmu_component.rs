//! An FMU instance of either version as a [`Simulator`]: the importer's
//! safe `Instance`, described by its `modelDescription.xml`.
//!
//! * Ports: one per scalar variable, one per element of an array
//!   ([`crate::simulator::element_name`]), from the description and the
//!   current values of the structural parameters (`Layout`); clocks are
//!   not ports.
//! * Structural parameters (FMI 3.0): setting one while the instance is
//!   instantiated enters Configuration Mode (`fmi3EnterConfigurationMode`),
//!   which the next other call leaves (`fmi3ExitConfigurationMode`); the
//!   arrays they size get their new ports then.
//! * An array input set one element at a time: the component keeps the
//!   array's values (from the start values) and sets the whole array, as
//!   FMI 3.0 requires.
//! * A model's request to stop (`fmi3DoStep`'s `terminateSimulation`, FMI
//!   2.0 `fmi2Discard` with `fmi2Terminated`) is kept and answered by
//!   [`Simulator::stop_requested`].

use std::collections::HashMap;

use plants::model::Causality;

use crate::import::{self, Fmu, ImportError, Instance, ModelDescription, StepEnd};
use crate::simulator::{element_name, Access, Element, Port, SimError, Simulator};
use crate::value::{Value, ValueType};

/// The sizes of an FMU's arrays: the values set for its structural
/// parameters (the others keep their start values).
#[derive(Clone, Debug, Default, PartialEq)]
pub(crate) struct Layout {
    sizes: HashMap<usize, u64>,
}

impl Layout {
    /// Notes that the variable at `index` was set to `value`; true if it is
    /// a structural parameter whose value changed (the ports change).
    pub(crate) fn note(&mut self, d: &ModelDescription, index: usize, value: &Value) -> bool {
        let Some(v) = d.variable_at(index) else { return false };
        if v.causality != import::Causality::StructuralParameter {
            return false;
        }
        let Some(size) = value.as_i128().and_then(|x| u64::try_from(x).ok()) else { return false };
        self.sizes.insert(index, size) != Some(size)
    }

    /// Whether any structural parameter was set away from its start.
    pub(crate) fn is_default(&self, d: &ModelDescription) -> bool {
        self.sizes.iter().all(|(&i, &n)| {
            d.variable_at(i).and_then(|v| v.start_value()).and_then(Value::as_i128) == Some(i128::from(n))
        })
    }

    /// The extents of variable `index` under these sizes.
    pub(crate) fn extents(&self, d: &ModelDescription, index: usize) -> Result<Vec<u64>, String> {
        d.extents(index, &|p| self.sizes.get(&p).copied())
    }

    /// The ports of `d` under these sizes.
    pub(crate) fn ports(&self, d: &ModelDescription) -> Result<Vec<Port>, String> {
        let variables = d.variables();
        // First pass: the ports of each variable (a range of port indices).
        let mut ranges = Vec::with_capacity(variables.len());
        let mut ports: Vec<Port> = Vec::with_capacity(variables.len());
        for (i, v) in variables.iter().enumerate() {
            let start = ports.len();
            if v.value_type == ValueType::Clock {
                ranges.push(start..start);
                continue;
            }
            let causality = match v.causality {
                import::Causality::Parameter | import::Causality::StructuralParameter => Causality::Parameter,
                import::Causality::CalculatedParameter => Causality::CalculatedParameter,
                import::Causality::Input => Causality::Input,
                import::Causality::Output => Causality::Output,
                import::Causality::Local | import::Causality::Independent => Causality::Local,
            };
            let base = Port {
                name: v.name.clone(),
                variable: v.name.clone(),
                vr: v.value_reference,
                value_type: v.value_type,
                causality,
                unit: v.unit().unwrap_or_default().to_string(),
                depends_on: None,
                element: None,
                structural: v.causality == import::Causality::StructuralParameter,
                start: v.start_value().cloned(),
            };
            if v.is_array() {
                let extents = self.extents(d, i).map_err(|e| format!("variable {}: {e}", v.name))?;
                let n: u64 = extents.iter().product();
                let len = usize::try_from(n).map_err(|_| format!("variable {}: {n} elements", v.name))?;
                let starts = v.start.as_deref().unwrap_or(&[]);
                for e in 0..len {
                    // One start value sets every element (FMI 3.0 2.4.7.5).
                    let start = match starts.len() {
                        1 => starts.first().cloned(),
                        k if k == len => starts.get(e).cloned(),
                        _ => None,
                    };
                    ports.push(Port {
                        name: element_name(&v.name, &extents, e as u64),
                        element: Some(Element { index: e, len }),
                        start,
                        ..base.clone()
                    });
                }
            } else {
                ports.push(base);
            }
            ranges.push(start..ports.len());
        }
        // Second pass: an output's direct inputs, as port indices.
        for dependency in d.output_dependencies() {
            let inputs = dependency
                .inputs
                .as_ref()
                .map(|list| list.iter().flat_map(|&input| ranges[input].clone()).collect::<Vec<usize>>());
            for p in ranges[dependency.output].clone() {
                ports[p].depends_on = inputs.clone();
            }
        }
        Ok(ports)
    }
}

/// The ports of an FMU's description at its default sizes (an array
/// whose size cannot be told gets no ports).
pub(crate) fn ports_of(d: &ModelDescription) -> Vec<Port> {
    Layout::default().ports(d).unwrap_or_default()
}

/// The values of the array inputs and parameters set element by element.
#[derive(Default)]
pub(crate) struct Shadows {
    arrays: HashMap<u32, Vec<Value>>,
}

impl Shadows {
    /// The array `vr` of `ports` with element `at` set to `value`: every
    /// value to set.
    pub(crate) fn with(&mut self, ports: &[Port], at: Access, element: Element, value: &Value) -> &[Value] {
        let values = self.arrays.entry(at.vr).or_insert_with(|| {
            let mut values = vec![Value::zero(at.value_type); element.len];
            for p in ports.iter().filter(|p| p.vr == at.vr) {
                if let (Some(e), Some(start)) = (p.element, &p.start) {
                    if e.index < values.len() {
                        values[e.index] = start.clone();
                    }
                }
            }
            values
        });
        if element.index < values.len() {
            values[element.index] = value.clone();
        }
        values
    }

    /// Forgets every array (their sizes changed, or the instance was reset).
    pub(crate) fn clear(&mut self) {
        self.arrays.clear();
    }
}

/// A get or set of a signal as an error names it: `get Int32 count (vr 4)`.
fn describe_access(what: &str, d: &ModelDescription, at: Access) -> String {
    match d.variable_by_reference(at.value_type, at.vr) {
        Some(v) => format!("{what} {} {} (vr {})", at.value_type, v.name, at.vr),
        None => format!("{what} {} vr {}", at.value_type, at.vr),
    }
}

/// Why a get or set of a signal failed.
#[derive(Debug)]
pub(crate) enum SignalError {
    /// The FMI call (named) failed.
    Call(String, Box<ImportError>),
    /// The structural parameters give no sizes.
    Layout(String),
}

impl SignalError {
    /// The failure as `component`'s at `time`.
    pub(crate) fn at(self, component: &str, time: f64) -> SimError {
        let (call, message) = match self {
            SignalError::Call(call, e) => (call, e.to_string()),
            SignalError::Layout(m) => {
                ("fmi3ExitConfigurationMode".to_string(), format!("the structural parameters give no array sizes: {m}"))
            }
        };
        SimError::Call { component: component.to_string(), call, time, message }
    }
}

/// The signals of an FMU instance: its ports (laid out anew when
/// structural parameters change them), Configuration Mode around the sets
/// of structural parameters, and the arrays set element by element. Shared
/// by the Co-Simulation and the Model Exchange components.
pub(crate) struct Signals {
    pub(crate) ports: Vec<Port>,
    layout: Layout,
    shadows: Shadows,
    configuring: bool,
    /// Initialization is over (structural parameters are fixed then).
    pub(crate) initialized: bool,
}

impl Signals {
    /// The signals of `d` at its default sizes.
    pub(crate) fn new(d: &ModelDescription) -> Signals {
        Signals {
            ports: ports_of(d),
            layout: Layout::default(),
            shadows: Shadows::default(),
            configuring: false,
            initialized: false,
        }
    }

    /// The sizes the structural parameters give (for Model Exchange's state vector).
    #[cfg(feature = "model-exchange")]
    pub(crate) fn layout(&self) -> &Layout {
        &self.layout
    }

    /// Leaves Configuration Mode if in it, and lays the ports out anew.
    pub(crate) fn configured(&mut self, instance: &mut Instance) -> Result<(), SignalError> {
        if !self.configuring {
            return Ok(());
        }
        self.configuring = false;
        instance
            .exit_configuration_mode()
            .map_err(|e| SignalError::Call("fmi3ExitConfigurationMode".into(), Box::new(e)))?;
        self.ports = self.layout.ports(instance.description()).map_err(SignalError::Layout)?;
        self.shadows.clear();
        Ok(())
    }

    /// Reads one signal.
    pub(crate) fn get(&mut self, instance: &mut Instance, at: Access) -> Result<Value, SignalError> {
        self.configured(instance)?;
        let n = at.element.map_or(1, |e| e.len);
        let call = |i: &Instance| describe_access("get", i.description(), at);
        let values =
            instance.get_values(at.vr, at.value_type, n).map_err(|e| SignalError::Call(call(instance), Box::new(e)))?;
        let index = at.element.map_or(0, |e| e.index);
        values.into_iter().nth(index).ok_or_else(|| {
            let e = ImportError::ValueOutOfType { function: "get", value: format!("no element {} of {n}", index + 1) };
            SignalError::Call(call(instance), Box::new(e))
        })
    }

    /// Sets one signal: a structural parameter of an instance not yet
    /// initialized in Configuration Mode (entered for it, left by the next
    /// other call), an array element with the array's other values.
    pub(crate) fn set(&mut self, instance: &mut Instance, at: Access, value: &Value) -> Result<(), SignalError> {
        let structural = self.ports.iter().any(|p| p.vr == at.vr && p.structural);
        if structural && !self.initialized {
            if !self.configuring {
                instance
                    .enter_configuration_mode()
                    .map_err(|e| SignalError::Call("fmi3EnterConfigurationMode".into(), Box::new(e)))?;
                self.configuring = true;
            }
            let d = instance.description();
            if let Some(index) = d.index_by_reference(at.value_type, at.vr) {
                // The ports of the new sizes at once: the parameters set next
                // (in the system file's order) may name the new elements.
                if self.layout.note(d, index, value) {
                    self.ports = self.layout.ports(d).map_err(SignalError::Layout)?;
                    self.shadows.clear();
                }
            }
        } else {
            self.configured(instance)?;
        }
        let call = |i: &Instance| describe_access("set", i.description(), at);
        let result = match at.element {
            None => instance.set_values(at.vr, at.value_type, std::slice::from_ref(value)),
            Some(element) => {
                let values = self.shadows.with(&self.ports, at, element, value).to_vec();
                instance.set_values(at.vr, at.value_type, &values)
            }
        };
        result.map_err(|e| SignalError::Call(call(instance), Box::new(e)))
    }

    /// Whether the instance can be reset and keep its ports: no structural
    /// parameter changed the sizes.
    pub(crate) fn resettable(&self, d: &ModelDescription) -> bool {
        self.layout.is_default(d)
    }

    /// After a reset: back to instantiated.
    pub(crate) fn reset(&mut self) {
        self.initialized = false;
        self.configuring = false;
        self.shadows.clear();
    }
}

/// One instance of an imported FMU.
pub struct FmuComponent {
    name: String,
    instance: Instance,
    signals: Signals,
    time: f64,
    can_reset: bool,
    stop: Option<f64>,
}

impl FmuComponent {
    /// Instantiates `fmu` as `name`.
    pub fn new(fmu: &Fmu, name: &str) -> Result<Self, ImportError> {
        let instance = fmu.instantiate(name)?;
        Ok(FmuComponent {
            name: name.to_string(),
            signals: Signals::new(fmu.description()),
            instance,
            time: 0.0,
            can_reset: true,
            stop: None,
        })
    }

    fn fail(&self, call: &str, e: ImportError) -> SimError {
        SimError::Call { component: self.name.clone(), call: call.to_string(), time: self.time, message: e.to_string() }
    }

    /// The instance, for FMU-specific calls (states, logging).
    pub fn instance_mut(&mut self) -> &mut Instance {
        &mut self.instance
    }

    /// The FMI function of a call, in this FMU's version.
    fn function(&self, fmi2: &'static str, fmi3: &'static str) -> &'static str {
        match self.instance.version() {
            import::FmiVersion::Fmi2 => fmi2,
            import::FmiVersion::Fmi3 => fmi3,
        }
    }

    /// A get or set of Float64 variable `vr` as an error names it:
    /// `fmi3GetFloat64(count)`.
    fn real_call(&self, fmi2: &'static str, fmi3: &'static str, vr: u32) -> String {
        let function = self.function(fmi2, fmi3);
        match self.instance.description().variable_by_reference(ValueType::Float64, vr) {
            Some(v) => format!("{function}({})", v.name),
            None => format!("{function}(vr {vr})"),
        }
    }

    fn configured(&mut self) -> Result<(), SimError> {
        self.signals.configured(&mut self.instance).map_err(|e| e.at(&self.name, self.time))
    }
}

impl Simulator for FmuComponent {
    fn name(&self) -> &str {
        &self.name
    }
    fn ports(&self) -> &[Port] {
        &self.signals.ports
    }
    fn set_real(&mut self, vr: u32, value: f64) -> Result<(), SimError> {
        self.configured()?;
        self.instance
            .set_float64(&[vr], &[value])
            .map_err(|e| self.fail(&self.real_call("fmi2SetReal", "fmi3SetFloat64", vr), e))
    }
    fn get_real(&mut self, vr: u32) -> Result<f64, SimError> {
        let mut v = [0.0];
        self.instance
            .get_float64(&[vr], &mut v)
            .map_err(|e| self.fail(&self.real_call("fmi2GetReal", "fmi3GetFloat64", vr), e))?;
        Ok(v[0])
    }
    fn get_value(&mut self, at: Access) -> Result<Value, SimError> {
        self.signals.get(&mut self.instance, at).map_err(|e| e.at(&self.name, self.time))
    }
    fn set_value(&mut self, at: Access, value: &Value) -> Result<(), SimError> {
        self.signals.set(&mut self.instance, at, value).map_err(|e| e.at(&self.name, self.time))
    }
    fn enter_initialization(&mut self, start_time: f64, stop_time: f64) -> Result<(), SimError> {
        self.configured()?;
        self.time = start_time;
        self.instance
            .setup_experiment(None, start_time, Some(stop_time))
            .map_err(|e| self.fail("fmi2SetupExperiment", e))?;
        self.instance
            .enter_initialization_mode()
            .map_err(|e| self.fail(self.function("fmi2EnterInitializationMode", "fmi3EnterInitializationMode"), e))
    }
    fn exit_initialization(&mut self) -> Result<(), SimError> {
        self.signals.initialized = true;
        self.instance
            .exit_initialization_mode()
            .map_err(|e| self.fail(self.function("fmi2ExitInitializationMode", "fmi3ExitInitializationMode"), e))
    }
    fn do_step(&mut self, t: f64, h: f64) -> Result<(), SimError> {
        self.time = t;
        match self.instance.do_step(t, h, true) {
            Ok(StepEnd::Completed) => Ok(()),
            Ok(StepEnd::Terminated { time }) => {
                self.stop.get_or_insert(time);
                Ok(())
            }
            Err(e) => Err(self.fail(self.function("fmi2DoStep", "fmi3DoStep"), e)),
        }
    }
    fn reset(&mut self) -> Result<bool, SimError> {
        // Arrays resized by structural parameters: rebuild (the system's
        // connections name their ports).
        if !self.can_reset || !self.signals.resettable(self.instance.description()) {
            return Ok(false);
        }
        match self.instance.reset() {
            Ok(()) => {
                self.time = 0.0;
                self.stop = None;
                self.signals.reset();
                Ok(true)
            }
            Err(_) => {
                self.can_reset = false;
                Ok(false)
            }
        }
    }
    fn stop_requested(&mut self) -> Result<Option<f64>, SimError> {
        Ok(self.stop)
    }
}
