//! A safe FMU instance of either version: the calls both interfaces share
//! and those of Co-Simulation (the Model Exchange calls are in
//! [`super::model_exchange`]), one API over the FMI 2.0 and FMI 3.0
//! bindings.
//!
//! Every call turns the returned status into a `Result`: OK -> `Ok`;
//! Warning -> logged (to the instance's sink and its recent messages) and
//! `Ok`; Discard, Error, Fatal, Pending -> [`ImportError::Call`] with the
//! instance, the function, the status and the instance's last logged
//! messages. After Fatal the instance refuses every further call
//! ([`ImportError::InstanceUnusable`]); dropping it still frees it.
//!
//! The two versions meet here:
//! * types: Float64 is FMI 2.0's Real (`get_real` is `get_float64`), Int32
//!   its Integer; the other FMI 3.0 types (Float32, Int8 ... UInt64,
//!   Binary) are refused on an FMI 2.0 instance ([`ImportError::NotInVersion`]);
//!   an Enumeration is read as Int64 ([`Instance::get_enumeration`]), through
//!   `fmi2GetInteger` on FMI 2.0;
//! * arrays (FMI 3.0): the get/set calls take the values of every element
//!   of every variable, row-major, in one buffer;
//! * initialization: [`Instance::setup_experiment`] is `fmi2SetupExperiment`
//!   in FMI 2.0 and, in FMI 3.0, keeps the tolerance, start and stop time
//!   for `fmi3EnterInitializationMode` ([`Instance::enter_initialization_mode`]);
//! * the end of a step ([`StepEnd`]): FMI 2.0 `fmi2Discard` followed by
//!   `fmi2GetBooleanStatus(fmi2Terminated)` = true, or FMI 3.0
//!   `terminateSimulation`, is the model asking to stop, not an error;
//! * Configuration Mode (structural parameters) is FMI 3.0 only.
//!
//! The instance does not check the FMI call order itself (the FMU must, and
//! reports violations as Error).

#![deny(unsafe_code)]

use std::ffi::{c_int, CString};
use std::sync::atomic::Ordering;
use std::sync::Arc;

use super::binding::{c_strings, Expander, LogContext, LogMessage, LogSink, RawStatus, Status};
pub use super::binding::{FmuState, RawCalls};
use super::fmi2::binding::{Fmi2Boolean, RawInstance as Raw2, FMI2_FALSE, FMI2_TRUE};
use super::fmi3::binding::RawInstance as Raw3;
use super::model::{Capabilities, FmiVersion, Interface, ModelDescription};
use super::{FmuInner, ImportError};

/// How to instantiate.
#[derive(Clone)]
pub struct InstanceOptions {
    /// `visible` argument of the instantiation (default false).
    pub visible: bool,
    /// `loggingOn` argument of the instantiation (default false).
    pub logging_on: bool,
    /// Where the messages go; `None` = only kept for error reports.
    /// Default: [`super::binding::stderr_sink`].
    pub sink: Option<LogSink>,
    /// How many recent messages to keep (for error reports and
    /// [`Instance::recent_messages`]); default 32.
    pub keep_messages: usize,
}

impl Default for InstanceOptions {
    fn default() -> Self {
        InstanceOptions {
            visible: false,
            logging_on: false,
            sink: Some(super::binding::stderr_sink()),
            keep_messages: 32,
        }
    }
}

impl std::fmt::Debug for InstanceOptions {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("InstanceOptions")
            .field("visible", &self.visible)
            .field("logging_on", &self.logging_on)
            .field("sink", &self.sink.as_ref().map(|_| "<fn>"))
            .field("keep_messages", &self.keep_messages)
            .finish()
    }
}

/// `fmi2StatusKind`, for the FMI 2.0 `get_*_status` functions.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StatusKind {
    /// `fmi2DoStepStatus`.
    DoStepStatus = 0,
    /// `fmi2PendingStatus`.
    PendingStatus = 1,
    /// `fmi2LastSuccessfulTime`.
    LastSuccessfulTime = 2,
    /// `fmi2Terminated`.
    Terminated = 3,
}

/// How a Co-Simulation step ended.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum StepEnd {
    /// The step reached `t + h`.
    Completed,
    /// The model asked to stop the simulation (FMI 3.0 `terminateSimulation`;
    /// FMI 2.0 `fmi2Discard` with `fmi2Terminated` true): a normal end.
    Terminated {
        /// Where it stopped: FMI 3.0 `lastSuccessfulTime`, FMI 2.0
        /// `fmi2LastSuccessfulTime` (the step's end if the FMU does not
        /// tell it).
        time: f64,
    },
}

/// The version's binding of one instance.
pub(super) enum Raw {
    Fmi2(Raw2),
    Fmi3(Raw3),
}

/// An instance of one interface of an FMU of either version. Freed on drop.
/// `Send` (usable from another thread), not `Sync` (calls need `&mut`).
/// The Co-Simulation calls refuse to run on a Model Exchange instance.
pub struct Instance {
    pub(super) raw: Raw,
    name: String,
    interface: Interface,
    fatal: bool,
    /// FMI 3.0: what `setup_experiment` gave, for `enter_initialization_mode`.
    experiment: (Option<f64>, f64, Option<f64>),
    bool_scratch: Vec<Fmi2Boolean>,
    byte_scratch: Vec<u8>,
    int_scratch: Vec<i32>,
    // Keeps the extracted folder (resources) alive while the FMU may use it.
    fmu: Arc<FmuInner>,
}

impl std::fmt::Debug for Instance {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Instance")
            .field("name", &self.name)
            .field("model", &self.fmu.description.model_name())
            .field("fatal", &self.fatal)
            .finish_non_exhaustive()
    }
}

/// `(fmi2 name, fmi3 name)` of one call.
type Names = (&'static str, &'static str);

macro_rules! fmi3_only_types {
    ($($get:ident $get3:literal $set:ident $set3:literal $t:ty;)+) => {
        impl Instance {
            $(
                #[doc = concat!("`", $get3, "` into `values` (every element of every variable, row-major); FMI 3.0 only.")]
                pub fn $get(&mut self, vrs: &[u32], values: &mut [$t]) -> Result<(), ImportError> {
                    const F: &str = $get3;
                    self.usable(F)?;
                    let raw = match &mut self.raw {
                        Raw::Fmi3(r) => r.$get(vrs, values),
                        Raw::Fmi2(_) => return Err(self.not_in_version(F)),
                    };
                    self.check(F, raw)
                }
                #[doc = concat!("`", $set3, "` (every element of every variable, row-major); FMI 3.0 only.")]
                pub fn $set(&mut self, vrs: &[u32], values: &[$t]) -> Result<(), ImportError> {
                    const F: &str = $set3;
                    self.usable(F)?;
                    let raw = match &mut self.raw {
                        Raw::Fmi3(r) => r.$set(vrs, values),
                        Raw::Fmi2(_) => return Err(self.not_in_version(F)),
                    };
                    self.check(F, raw)
                }
            )+
        }
    };
}

fmi3_only_types! {
    get_float32 "fmi3GetFloat32" set_float32 "fmi3SetFloat32" f32;
    get_int8 "fmi3GetInt8" set_int8 "fmi3SetInt8" i8;
    get_uint8 "fmi3GetUInt8" set_uint8 "fmi3SetUInt8" u8;
    get_int16 "fmi3GetInt16" set_int16 "fmi3SetInt16" i16;
    get_uint16 "fmi3GetUInt16" set_uint16 "fmi3SetUInt16" u16;
    get_uint32 "fmi3GetUInt32" set_uint32 "fmi3SetUInt32" u32;
    get_int64 "fmi3GetInt64" set_int64 "fmi3SetInt64" i64;
    get_uint64 "fmi3GetUInt64" set_uint64 "fmi3SetUInt64" u64;
}

impl Instance {
    pub(crate) fn new(
        fmu: Arc<FmuInner>,
        interface: Interface,
        name: &str,
        options: InstanceOptions,
    ) -> Result<Instance, ImportError> {
        let version = fmu.description.fmi();
        let function = match (version, interface) {
            (FmiVersion::Fmi2, _) => "fmi2Instantiate",
            (FmiVersion::Fmi3, Interface::CoSimulation) => "fmi3InstantiateCoSimulation",
            (FmiVersion::Fmi3, Interface::ModelExchange) => "fmi3InstantiateModelExchange",
        };
        let invalid =
            |what: &str| ImportError::InvalidString { instance: name.to_string(), function, what: what.to_string() };
        let c_name = CString::new(name).map_err(|_| invalid("the instance name"))?;
        let token = CString::new(fmu.description.guid()).map_err(|_| invalid("the GUID"))?;
        let resources = match version {
            FmiVersion::Fmi2 => fmu.resource_uri.as_str(),
            FmiVersion::Fmi3 => fmu.resource_path.as_str(),
        };
        let location = CString::new(resources).map_err(|_| invalid("the resource location"))?;
        let described = Arc::clone(&fmu);
        let expand: Expander = Arc::new(move |m: &str| described.description.expand_value_references(m));
        let context = LogContext::named(options.sink, options.keep_messages, Some(expand), name, version);
        let binding = fmu.binding(interface).ok_or_else(|| ImportError::InterfaceNotOffered {
            fmu: fmu.archive.fmu_path().to_path_buf(),
            interface,
            offered: fmu.description.interfaces(),
        })?;
        let failed = |context: Arc<LogContext>| ImportError::Instantiate {
            fmu: fmu.archive.fmu_path().to_path_buf(),
            function,
            instance: name.to_string(),
            messages: context.recent().iter().map(ToString::to_string).collect(),
        };
        let (binding, visible, logging) = (Arc::clone(binding), options.visible, options.logging_on);
        let raw = match version {
            FmiVersion::Fmi2 => Raw::Fmi2(
                Raw2::instantiate(binding, interface, &c_name, &token, &location, visible, logging, context)
                    .map_err(failed)?,
            ),
            FmiVersion::Fmi3 => Raw::Fmi3(
                Raw3::instantiate(binding, interface, &c_name, &token, &location, visible, logging, context)
                    .map_err(failed)?,
            ),
        };
        Ok(Instance {
            raw,
            name: name.to_string(),
            interface,
            fatal: false,
            experiment: (None, 0.0, None),
            bool_scratch: Vec::new(),
            byte_scratch: Vec::new(),
            int_scratch: Vec::new(),
            fmu,
        })
    }

    /// The interface this instance was made for.
    pub fn interface(&self) -> Interface {
        self.interface
    }

    /// The FMI version of the FMU.
    pub fn version(&self) -> FmiVersion {
        match self.raw {
            Raw::Fmi2(_) => FmiVersion::Fmi2,
            Raw::Fmi3(_) => FmiVersion::Fmi3,
        }
    }

    /// The name of a call in this instance's version.
    pub(super) fn pick(&self, names: Names) -> &'static str {
        match self.raw {
            Raw::Fmi2(_) => names.0,
            Raw::Fmi3(_) => names.1,
        }
    }

    /// The capability flags of this instance's interface.
    fn capabilities(&self) -> Capabilities {
        self.fmu.description.capabilities(self.interface).unwrap_or_default()
    }

    /// Refuses a call of the other interface.
    pub(super) fn interface_is(&self, interface: Interface, function: &'static str) -> Result<(), ImportError> {
        if self.interface == interface {
            Ok(())
        } else {
            Err(ImportError::WrongInterface { instance: self.name.clone(), function, interface: self.interface })
        }
    }

    pub(super) fn not_in_version(&self, function: &'static str) -> ImportError {
        ImportError::NotInVersion { instance: self.name.clone(), function, version: self.version() }
    }

    /// The raw `fmi2GetReal`/`fmi2SetReal`/`fmi2DoStep` and the component
    /// handle of an FMI 2.0 instance, for a bare baseline loop (`None` for
    /// FMI 3.0); calling them is `unsafe` (see [`RawCalls`] for the rules).
    /// Borrows the instance mutably, so no checked call can interleave.
    pub fn raw_calls(&mut self) -> Option<RawCalls<'_>> {
        match &mut self.raw {
            Raw::Fmi2(r) => Some(r.raw_calls()),
            Raw::Fmi3(_) => None,
        }
    }

    /// The instance name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The FMU's model description.
    pub fn description(&self) -> &ModelDescription {
        &self.fmu.description
    }

    /// Whether a call returned Fatal (the instance is then unusable).
    pub fn is_fatal(&self) -> bool {
        self.fatal
    }

    fn context(&self) -> &LogContext {
        match &self.raw {
            Raw::Fmi2(r) => r.context(),
            Raw::Fmi3(r) => r.context(),
        }
    }

    /// The last messages logged by (or about) this instance, oldest first.
    pub fn recent_messages(&self) -> Vec<LogMessage> {
        self.context().recent()
    }

    /// Remove and return the kept messages.
    pub fn take_messages(&self) -> Vec<LogMessage> {
        self.context().take()
    }

    pub(super) fn usable(&self, function: &'static str) -> Result<(), ImportError> {
        if self.fatal {
            Err(ImportError::InstanceUnusable { instance: self.name.clone(), function })
        } else {
            Ok(())
        }
    }

    pub(super) fn note(&self, status: Status, message: String) {
        let version = self.context().version;
        self.context().record(LogMessage {
            instance: self.name.clone(),
            status,
            category: "cosim".into(),
            message,
            version,
        });
    }

    pub(super) fn call_error(&self, function: &'static str, status: Status, extra: Option<&str>) -> ImportError {
        let mut messages: Vec<String> = self.context().recent().iter().map(ToString::to_string).collect();
        if let Some(extra) = extra {
            messages.push(extra.to_string());
        }
        ImportError::Call {
            model: self.fmu.description.model_name().to_string(),
            instance: self.name.clone(),
            function,
            status,
            messages,
        }
    }

    pub(super) fn check(&mut self, function: &'static str, raw: RawStatus) -> Result<(), ImportError> {
        let status = Status::from_raw(raw);
        match status {
            Status::Ok => Ok(()),
            Status::Warning => {
                self.note(Status::Warning, format!("{function} returned {}", status.named_for(function)));
                Ok(())
            }
            _ => {
                if status == Status::Fatal {
                    self.fatal = true;
                }
                Err(self.call_error(function, status, None))
            }
        }
    }

    fn require(&self, enabled: bool, capability: &'static str) -> Result<(), ImportError> {
        if enabled {
            Ok(())
        } else {
            Err(ImportError::NotSupported { model: self.fmu.description.model_name().to_string(), capability })
        }
    }

    /// `SetDebugLogging`: empty `categories` = all categories.
    pub fn set_debug_logging(&mut self, on: bool, categories: &[&str]) -> Result<(), ImportError> {
        let f = self.pick(("fmi2SetDebugLogging", "fmi3SetDebugLogging"));
        self.usable(f)?;
        let owned = c_strings(categories.iter().copied()).map_err(|i| ImportError::InvalidString {
            instance: self.name.clone(),
            function: f,
            what: format!("log category #{i}"),
        })?;
        let raw = match &mut self.raw {
            Raw::Fmi2(r) => r.set_debug_logging(on, &owned),
            Raw::Fmi3(r) => r.set_debug_logging(on, &owned),
        };
        self.check(f, raw)
    }

    /// The experiment: FMI 2.0 `fmi2SetupExperiment`; FMI 3.0 keeps it for
    /// `fmi3EnterInitializationMode`, which takes it.
    pub fn setup_experiment(
        &mut self,
        tolerance: Option<f64>,
        start_time: f64,
        stop_time: Option<f64>,
    ) -> Result<(), ImportError> {
        const F: &str = "fmi2SetupExperiment";
        self.usable(F)?;
        match &mut self.raw {
            Raw::Fmi2(r) => {
                let raw = r.setup_experiment(tolerance, start_time, stop_time);
                self.check(F, raw)
            }
            Raw::Fmi3(_) => {
                self.experiment = (tolerance, start_time, stop_time);
                Ok(())
            }
        }
    }

    /// `EnterInitializationMode` (FMI 3.0: with what
    /// [`Instance::setup_experiment`] gave).
    pub fn enter_initialization_mode(&mut self) -> Result<(), ImportError> {
        let f = self.pick(("fmi2EnterInitializationMode", "fmi3EnterInitializationMode"));
        self.usable(f)?;
        let (tolerance, start, stop) = self.experiment;
        let raw = match &mut self.raw {
            Raw::Fmi2(r) => r.enter_initialization_mode(),
            Raw::Fmi3(r) => r.enter_initialization_mode(tolerance, start, stop),
        };
        self.check(f, raw)
    }

    /// `ExitInitializationMode`.
    pub fn exit_initialization_mode(&mut self) -> Result<(), ImportError> {
        let f = self.pick(("fmi2ExitInitializationMode", "fmi3ExitInitializationMode"));
        self.usable(f)?;
        let raw = match &mut self.raw {
            Raw::Fmi2(r) => r.exit_initialization_mode(),
            Raw::Fmi3(r) => r.exit_initialization_mode(),
        };
        self.check(f, raw)
    }

    /// FMI 3.0 `fmi3EnterConfigurationMode` (structural parameters may then
    /// be set); FMI 2.0 has none.
    pub fn enter_configuration_mode(&mut self) -> Result<(), ImportError> {
        const F: &str = "fmi3EnterConfigurationMode";
        self.usable(F)?;
        let raw = match &mut self.raw {
            Raw::Fmi3(r) => r.enter_configuration_mode(),
            Raw::Fmi2(_) => return Err(self.not_in_version(F)),
        };
        self.check(F, raw)
    }

    /// FMI 3.0 `fmi3ExitConfigurationMode`.
    pub fn exit_configuration_mode(&mut self) -> Result<(), ImportError> {
        const F: &str = "fmi3ExitConfigurationMode";
        self.usable(F)?;
        let raw = match &mut self.raw {
            Raw::Fmi3(r) => r.exit_configuration_mode(),
            Raw::Fmi2(_) => return Err(self.not_in_version(F)),
        };
        self.check(F, raw)
    }

    /// `Terminate`.
    pub fn terminate(&mut self) -> Result<(), ImportError> {
        let f = self.pick(("fmi2Terminate", "fmi3Terminate"));
        self.usable(f)?;
        let raw = match &mut self.raw {
            Raw::Fmi2(r) => r.terminate(),
            Raw::Fmi3(r) => r.terminate(),
        };
        self.check(f, raw)
    }

    /// `Reset`.
    pub fn reset(&mut self) -> Result<(), ImportError> {
        let f = self.pick(("fmi2Reset", "fmi3Reset"));
        self.usable(f)?;
        let raw = match &mut self.raw {
            Raw::Fmi2(r) => r.reset(),
            Raw::Fmi3(r) => r.reset(),
        };
        self.check(f, raw)
    }

    /// `fmi2CancelStep` (FMI 2.0 only).
    pub fn cancel_step(&mut self) -> Result<(), ImportError> {
        const F: &str = "fmi2CancelStep";
        self.usable(F)?;
        self.interface_is(Interface::CoSimulation, F)?;
        let raw = match &mut self.raw {
            Raw::Fmi2(r) => r.cancel_step(),
            Raw::Fmi3(_) => return Err(self.not_in_version(F)),
        };
        self.check(F, raw)
    }

    /// `GetFloat64` (FMI 2.0 `fmi2GetReal`) into `values` (no allocation;
    /// FMI 2.0: one value a reference).
    pub fn get_float64(&mut self, vrs: &[u32], values: &mut [f64]) -> Result<(), ImportError> {
        let f = self.pick(("fmi2GetReal", "fmi3GetFloat64"));
        self.usable(f)?;
        let raw = match &mut self.raw {
            Raw::Fmi2(r) => r.get_float64(vrs, values)?,
            Raw::Fmi3(r) => r.get_float64(vrs, values),
        };
        self.check(f, raw)
    }

    /// `SetFloat64` (FMI 2.0 `fmi2SetReal`; no allocation).
    pub fn set_float64(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), ImportError> {
        let f = self.pick(("fmi2SetReal", "fmi3SetFloat64"));
        self.usable(f)?;
        let raw = match &mut self.raw {
            Raw::Fmi2(r) => r.set_float64(vrs, values)?,
            Raw::Fmi3(r) => r.set_float64(vrs, values),
        };
        self.check(f, raw)
    }

    /// FMI 2.0's name of [`Instance::get_float64`].
    pub fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> Result<(), ImportError> {
        self.get_float64(vrs, values)
    }

    /// FMI 2.0's name of [`Instance::set_float64`].
    pub fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), ImportError> {
        self.set_float64(vrs, values)
    }

    /// `GetInt32` (FMI 2.0 `fmi2GetInteger`, also for its Enumerations).
    pub fn get_int32(&mut self, vrs: &[u32], values: &mut [i32]) -> Result<(), ImportError> {
        let f = self.pick(("fmi2GetInteger", "fmi3GetInt32"));
        self.usable(f)?;
        let raw = match &mut self.raw {
            Raw::Fmi2(r) => r.get_int32(vrs, values)?,
            Raw::Fmi3(r) => r.get_int32(vrs, values),
        };
        self.check(f, raw)
    }

    /// `SetInt32` (FMI 2.0 `fmi2SetInteger`).
    pub fn set_int32(&mut self, vrs: &[u32], values: &[i32]) -> Result<(), ImportError> {
        let f = self.pick(("fmi2SetInteger", "fmi3SetInt32"));
        self.usable(f)?;
        let raw = match &mut self.raw {
            Raw::Fmi2(r) => r.set_int32(vrs, values)?,
            Raw::Fmi3(r) => r.set_int32(vrs, values),
        };
        self.check(f, raw)
    }

    /// FMI 2.0's name of [`Instance::get_int32`].
    pub fn get_integer(&mut self, vrs: &[u32], values: &mut [i32]) -> Result<(), ImportError> {
        self.get_int32(vrs, values)
    }

    /// FMI 2.0's name of [`Instance::set_int32`].
    pub fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Result<(), ImportError> {
        self.set_int32(vrs, values)
    }

    /// The values of Enumeration variables: FMI 3.0 `fmi3GetInt64`, FMI 2.0
    /// `fmi2GetInteger` widened.
    pub fn get_enumeration(&mut self, vrs: &[u32], values: &mut [i64]) -> Result<(), ImportError> {
        match self.raw {
            Raw::Fmi3(_) => self.get_int64(vrs, values),
            Raw::Fmi2(_) => {
                let mut ints = std::mem::take(&mut self.int_scratch);
                ints.clear();
                ints.resize(values.len(), 0);
                let result = self.get_int32(vrs, &mut ints);
                for (out, &x) in values.iter_mut().zip(&ints) {
                    *out = i64::from(x);
                }
                self.int_scratch = ints;
                result
            }
        }
    }

    /// Sets Enumeration variables: FMI 3.0 `fmi3SetInt64`, FMI 2.0
    /// `fmi2SetInteger` (a value past i32 is refused).
    pub fn set_enumeration(&mut self, vrs: &[u32], values: &[i64]) -> Result<(), ImportError> {
        match self.raw {
            Raw::Fmi3(_) => self.set_int64(vrs, values),
            Raw::Fmi2(_) => {
                let ints = values.iter().map(|&x| i32::try_from(x)).collect::<Result<Vec<i32>, _>>().map_err(|_| {
                    ImportError::ValueOutOfType {
                        function: "fmi2SetInteger",
                        value: values.iter().map(|x| x.to_string()).collect::<Vec<_>>().join(" "),
                    }
                })?;
                self.set_int32(vrs, &ints)
            }
        }
    }

    /// `GetBoolean` (an internal buffer is reused across calls).
    pub fn get_boolean(&mut self, vrs: &[u32], values: &mut [bool]) -> Result<(), ImportError> {
        let f = self.pick(("fmi2GetBoolean", "fmi3GetBoolean"));
        self.usable(f)?;
        match &mut self.raw {
            Raw::Fmi2(r) => {
                if vrs.len() != values.len() {
                    return Err(ImportError::LengthMismatch {
                        function: f,
                        value_references: vrs.len(),
                        values: values.len(),
                    });
                }
                self.bool_scratch.clear();
                self.bool_scratch.resize(vrs.len(), FMI2_FALSE);
                let raw = r.get_boolean(vrs, &mut self.bool_scratch)?;
                self.check(f, raw)?;
                for (out, &b) in values.iter_mut().zip(&self.bool_scratch) {
                    *out = b != FMI2_FALSE;
                }
            }
            Raw::Fmi3(r) => {
                self.byte_scratch.clear();
                self.byte_scratch.resize(values.len(), 0);
                let raw = r.get_boolean(vrs, &mut self.byte_scratch);
                self.check(f, raw)?;
                for (out, &b) in values.iter_mut().zip(&self.byte_scratch) {
                    *out = b != 0;
                }
            }
        }
        Ok(())
    }

    /// `SetBoolean` (an internal buffer is reused across calls).
    pub fn set_boolean(&mut self, vrs: &[u32], values: &[bool]) -> Result<(), ImportError> {
        let f = self.pick(("fmi2SetBoolean", "fmi3SetBoolean"));
        self.usable(f)?;
        let raw = match &mut self.raw {
            Raw::Fmi2(r) => {
                self.bool_scratch.clear();
                self.bool_scratch.extend(values.iter().map(|&b| if b { FMI2_TRUE } else { FMI2_FALSE }));
                r.set_boolean(vrs, &self.bool_scratch)?
            }
            Raw::Fmi3(r) => r.set_boolean(vrs, values),
        };
        self.check(f, raw)
    }

    /// `GetString`, copied into `values` (their buffers are reused). A NULL
    /// string from the FMU reads as "" and is logged as a warning.
    pub fn get_string(&mut self, vrs: &[u32], values: &mut [String]) -> Result<(), ImportError> {
        let f = self.pick(("fmi2GetString", "fmi3GetString"));
        self.usable(f)?;
        let (raw, null_at) = match &mut self.raw {
            Raw::Fmi2(r) => r.get_string(vrs, values)?,
            Raw::Fmi3(r) => r.get_string(vrs, values),
        };
        self.check(f, raw)?;
        if let Some(i) = null_at {
            self.note(
                Status::Warning,
                format!(
                    "{f} returned NULL for value #{} (vr {}); read as \"\"",
                    i + 1,
                    vrs.get(i).or(vrs.last()).copied().unwrap_or(0)
                ),
            );
        }
        Ok(())
    }

    /// `SetString`.
    pub fn set_string(&mut self, vrs: &[u32], values: &[&str]) -> Result<(), ImportError> {
        let f = self.pick(("fmi2SetString", "fmi3SetString"));
        self.usable(f)?;
        let owned = c_strings(values.iter().copied()).map_err(|i| ImportError::InvalidString {
            instance: self.name.clone(),
            function: f,
            what: format!("value #{i}"),
        })?;
        let raw = match &mut self.raw {
            Raw::Fmi2(r) => r.set_string(vrs, &owned)?,
            Raw::Fmi3(r) => r.set_string(vrs, &owned),
        };
        self.check(f, raw)
    }

    /// FMI 3.0 `fmi3GetBinary`, copied into `values` (their buffers are
    /// reused); a NULL value of non-zero size reads as empty, with a warning.
    pub fn get_binary(&mut self, vrs: &[u32], values: &mut [Vec<u8>]) -> Result<(), ImportError> {
        const F: &str = "fmi3GetBinary";
        self.usable(F)?;
        let (raw, null_at) = match &mut self.raw {
            Raw::Fmi3(r) => r.get_binary(vrs, values),
            Raw::Fmi2(_) => return Err(self.not_in_version(F)),
        };
        self.check(F, raw)?;
        if let Some(i) = null_at {
            self.note(Status::Warning, format!("{F} returned NULL with a size for value #{}; read as empty", i + 1));
        }
        Ok(())
    }

    /// FMI 3.0 `fmi3SetBinary`.
    pub fn set_binary(&mut self, vrs: &[u32], values: &[&[u8]]) -> Result<(), ImportError> {
        const F: &str = "fmi3SetBinary";
        self.usable(F)?;
        let raw = match &mut self.raw {
            Raw::Fmi3(r) => r.set_binary(vrs, values),
            Raw::Fmi2(_) => return Err(self.not_in_version(F)),
        };
        self.check(F, raw)
    }

    /// `DoStep(t, h, noSetFMUStatePriorToCurrentPoint)` of Basic
    /// Co-Simulation. A model that asks to stop ends the step with
    /// [`StepEnd::Terminated`]: FMI 3.0 `terminateSimulation`, FMI 2.0
    /// `fmi2Discard` followed by `fmi2GetBooleanStatus(fmi2Terminated)` =
    /// true (a Discard without it stays an error). An FMI 3.0 early return
    /// (which Basic Co-Simulation does not allow) is an error.
    pub fn do_step(&mut self, t: f64, h: f64, no_set_prior: bool) -> Result<StepEnd, ImportError> {
        let f = self.pick(("fmi2DoStep", "fmi3DoStep"));
        self.usable(f)?;
        self.interface_is(Interface::CoSimulation, f)?;
        match &mut self.raw {
            Raw::Fmi2(r) => {
                let raw = r.do_step(t, h, no_set_prior);
                if Status::from_raw(raw) == Status::Discard {
                    let (status, terminated) = r.get_boolean_status(StatusKind::Terminated as c_int);
                    if Status::from_raw(status) == Status::Ok && terminated {
                        let (status, time) = r.get_real_status(StatusKind::LastSuccessfulTime as c_int);
                        let time =
                            if Status::from_raw(status) == Status::Ok && time.is_finite() { time } else { t + h };
                        return Ok(StepEnd::Terminated { time });
                    }
                }
                self.check(f, raw)?;
                Ok(StepEnd::Completed)
            }
            Raw::Fmi3(r) => {
                let (raw, flags) = r.do_step(t, h, no_set_prior);
                self.check(f, raw)?;
                if flags.terminate_simulation {
                    let time = if flags.last_successful_time.is_finite() { flags.last_successful_time } else { t + h };
                    return Ok(StepEnd::Terminated { time });
                }
                if flags.early_return {
                    return Err(self.call_error(
                        f,
                        Status::Error,
                        Some(&format!(
                            "it returned early (earlyReturn = true, lastSuccessfulTime = {}) although it was \
                             instantiated with earlyReturnAllowed = false",
                            flags.last_successful_time
                        )),
                    ));
                }
                Ok(StepEnd::Completed)
            }
        }
    }

    /// FMI 3.0 `fmi3EnterStepMode` (after event mode in Co-Simulation).
    pub fn enter_step_mode(&mut self) -> Result<(), ImportError> {
        const F: &str = "fmi3EnterStepMode";
        self.usable(F)?;
        let raw = match &mut self.raw {
            Raw::Fmi3(r) => r.enter_step_mode(),
            Raw::Fmi2(_) => return Err(self.not_in_version(F)),
        };
        self.check(F, raw)
    }

    /// `fmi2SetRealInputDerivatives` (FMI 2.0 only).
    pub fn set_real_input_derivatives(
        &mut self,
        vrs: &[u32],
        orders: &[i32],
        values: &[f64],
    ) -> Result<(), ImportError> {
        const F: &str = "fmi2SetRealInputDerivatives";
        self.usable(F)?;
        self.interface_is(Interface::CoSimulation, F)?;
        let raw = match &mut self.raw {
            Raw::Fmi2(r) => r.set_real_input_derivatives(vrs, orders, values)?,
            Raw::Fmi3(_) => return Err(self.not_in_version(F)),
        };
        self.check(F, raw)
    }

    /// `fmi2GetRealOutputDerivatives` (FMI 2.0 only).
    pub fn get_real_output_derivatives(
        &mut self,
        vrs: &[u32],
        orders: &[i32],
        values: &mut [f64],
    ) -> Result<(), ImportError> {
        const F: &str = "fmi2GetRealOutputDerivatives";
        self.usable(F)?;
        self.interface_is(Interface::CoSimulation, F)?;
        let raw = match &mut self.raw {
            Raw::Fmi2(r) => r.get_real_output_derivatives(vrs, orders, values)?,
            Raw::Fmi3(_) => return Err(self.not_in_version(F)),
        };
        self.check(F, raw)
    }

    /// `GetDirectionalDerivative` (needs `providesDirectionalDerivative`):
    /// d unknowns / d knowns times `dv_known` into `dv_unknown` (FMI 3.0:
    /// every element of the knowns and unknowns).
    pub fn get_directional_derivative(
        &mut self,
        unknowns: &[u32],
        knowns: &[u32],
        dv_known: &[f64],
        dv_unknown: &mut [f64],
    ) -> Result<(), ImportError> {
        let f = self.pick(("fmi2GetDirectionalDerivative", "fmi3GetDirectionalDerivative"));
        self.usable(f)?;
        self.require(self.capabilities().provides_directional_derivative, "providesDirectionalDerivative")?;
        let raw = match &mut self.raw {
            Raw::Fmi2(r) => r.get_directional_derivative(unknowns, knowns, dv_known, dv_unknown)?,
            Raw::Fmi3(r) => r.get_directional_derivative(unknowns, knowns, dv_known, dv_unknown),
        };
        self.check(f, raw)
    }

    fn fmi2_status<T>(
        &mut self,
        function: &'static str,
        call: impl FnOnce(&mut Raw2) -> (RawStatus, T),
    ) -> Result<T, ImportError> {
        self.usable(function)?;
        self.interface_is(Interface::CoSimulation, function)?;
        let (raw, value) = match &mut self.raw {
            Raw::Fmi2(r) => call(r),
            Raw::Fmi3(_) => return Err(self.not_in_version(function)),
        };
        self.check(function, raw)?;
        Ok(value)
    }

    /// `fmi2GetStatus` (FMI 2.0 only).
    pub fn get_status(&mut self, kind: StatusKind) -> Result<Status, ImportError> {
        self.fmi2_status("fmi2GetStatus", |r| r.get_status(kind as c_int)).map(Status::from_raw)
    }

    /// `fmi2GetRealStatus` (e.g. `LastSuccessfulTime`; FMI 2.0 only).
    pub fn get_real_status(&mut self, kind: StatusKind) -> Result<f64, ImportError> {
        self.fmi2_status("fmi2GetRealStatus", |r| r.get_real_status(kind as c_int))
    }

    /// `fmi2GetIntegerStatus` (FMI 2.0 only).
    pub fn get_integer_status(&mut self, kind: StatusKind) -> Result<i32, ImportError> {
        self.fmi2_status("fmi2GetIntegerStatus", |r| r.get_integer_status(kind as c_int))
    }

    /// `fmi2GetBooleanStatus` (e.g. `Terminated` after a Discard; FMI 2.0 only).
    pub fn get_boolean_status(&mut self, kind: StatusKind) -> Result<bool, ImportError> {
        self.fmi2_status("fmi2GetBooleanStatus", |r| r.get_boolean_status(kind as c_int))
    }

    /// `fmi2GetStringStatus` (FMI 2.0 only).
    pub fn get_string_status(&mut self, kind: StatusKind) -> Result<String, ImportError> {
        self.fmi2_status("fmi2GetStringStatus", |r| r.get_string_status(kind as c_int))
    }

    fn state_or_error(
        &mut self,
        function: &'static str,
        raw: RawStatus,
        state: Option<FmuState>,
    ) -> Result<FmuState, ImportError> {
        self.check(function, raw)?;
        state.ok_or_else(|| self.call_error(function, Status::Error, Some("the FMU returned OK but a NULL state")))
    }

    /// `GetFMUstate` into a new state (needs `canGetAndSetFMUstate`).
    pub fn get_fmu_state(&mut self) -> Result<FmuState, ImportError> {
        let f = self.pick(("fmi2GetFMUstate", "fmi3GetFMUState"));
        self.usable(f)?;
        self.require(self.capabilities().can_get_and_set_fmu_state, "canGetAndSetFMUstate")?;
        let (raw, state) = match &mut self.raw {
            Raw::Fmi2(r) => r.get_fmu_state(),
            Raw::Fmi3(r) => r.get_fmu_state(),
        };
        self.state_or_error(f, raw, state)
    }

    /// `GetFMUstate` into an existing state (overwrites it).
    pub fn update_fmu_state(&mut self, state: &mut FmuState) -> Result<(), ImportError> {
        let f = self.pick(("fmi2GetFMUstate", "fmi3GetFMUState"));
        self.usable(f)?;
        let raw = match &mut self.raw {
            Raw::Fmi2(r) => r.update_fmu_state(state, &self.name)?,
            Raw::Fmi3(r) => r.update_fmu_state(state, &self.name)?,
        };
        self.check(f, raw)
    }

    /// `SetFMUstate`.
    pub fn set_fmu_state(&mut self, state: &FmuState) -> Result<(), ImportError> {
        let f = self.pick(("fmi2SetFMUstate", "fmi3SetFMUState"));
        self.usable(f)?;
        let raw = match &mut self.raw {
            Raw::Fmi2(r) => r.set_fmu_state(state, &self.name)?,
            Raw::Fmi3(r) => r.set_fmu_state(state, &self.name)?,
        };
        self.check(f, raw)
    }

    /// `FreeFMUstate`.
    pub fn free_fmu_state(&mut self, state: FmuState) -> Result<(), ImportError> {
        let f = self.pick(("fmi2FreeFMUstate", "fmi3FreeFMUState"));
        self.usable(f)?;
        let raw = match &mut self.raw {
            Raw::Fmi2(r) => r.free_fmu_state(state, &self.name)?,
            Raw::Fmi3(r) => r.free_fmu_state(state, &self.name)?,
        };
        self.check(f, raw)
    }

    /// `SerializedFMUstateSize` + `SerializeFMUstate` (needs
    /// `canSerializeFMUstate`).
    pub fn serialize_fmu_state(&mut self, state: &FmuState) -> Result<Vec<u8>, ImportError> {
        let f = self.pick(("fmi2SerializeFMUstate", "fmi3SerializeFMUState"));
        self.usable(f)?;
        self.require(self.capabilities().can_serialize_fmu_state, "canSerializeFMUstate")?;
        let (function, raw, bytes) = match &mut self.raw {
            Raw::Fmi2(r) => r.serialize_fmu_state(state, &self.name)?,
            Raw::Fmi3(r) => r.serialize_fmu_state(state, &self.name)?,
        };
        self.check(function, raw)?;
        Ok(bytes)
    }

    /// `DeSerializeFMUstate` into a new state (needs `canSerializeFMUstate`).
    pub fn deserialize_fmu_state(&mut self, bytes: &[u8]) -> Result<FmuState, ImportError> {
        let f = self.pick(("fmi2DeSerializeFMUstate", "fmi3DeserializeFMUState"));
        self.usable(f)?;
        self.require(self.capabilities().can_serialize_fmu_state, "canSerializeFMUstate")?;
        let (raw, state) = match &mut self.raw {
            Raw::Fmi2(r) => r.deserialize_fmu_state(bytes),
            Raw::Fmi3(r) => r.deserialize_fmu_state(bytes),
        };
        self.state_or_error(f, raw, state)
    }
}

impl Drop for Instance {
    fn drop(&mut self) {
        // `raw` frees the instance when it is dropped, right after this.
        self.fmu.live_instances.fetch_sub(1, Ordering::AcqRel);
    }
}
